"""The questionnaire page: the question, two anonymous videos per pair, a button under each.

Each click is POSTed to ``answer`` (JSON, ``Content-Type: application/json``) and kept in the
browser's ``localStorage``, from which the page offers the answers as a download (for a page opened
without the server). The page names no model: its media are the random names of
:func:`sb3_fog.judge.export_questionnaire`.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from typing import Any

_PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: sans-serif; max-width: 900px; margin: 2em auto; }}
.pair {{ border-top: 1px solid #ccc; padding: 1em 0; }}
.videos {{ display: flex; gap: 1em; }} .videos figure {{ margin: 0; text-align: center; }}
img {{ width: 400px; image-rendering: pixelated; }} button {{ font-size: 1em; margin-top: .5em; }}
.done {{ color: #080; }}
</style></head>
<body>
<h1>{question}</h1>
<p>For each pair, click the video that shows it more. Participant: <input id="participant" value="anonymous" maxlength="100"></p>
{pairs}
<p><button id="download">Download my answers</button> <span id="status"></span></p>
<script>
const answers = JSON.parse(localStorage.getItem("study_answers") || "[]");
function choose(pair, side) {{
  const answer = {{pair: pair, choice: side, participant: document.getElementById("participant").value,
                   time: new Date().toISOString()}};
  answers.push(answer);
  localStorage.setItem("study_answers", JSON.stringify(answers));
  document.getElementById("pair-" + pair + "-status").textContent = "chose " + side;
  fetch("answer", {{method: "POST", headers: {{"Content-Type": "application/json"}}, body: JSON.stringify(answer)}})
    .then(r => {{ document.getElementById("status").textContent = r.ok ? "saved" : "not saved: download them"; }})
    .catch(() => {{ document.getElementById("status").textContent = "offline: download your answers"; }});
}}
document.getElementById("download").onclick = () => {{
  const link = document.createElement("a");
  link.href = URL.createObjectURL(new Blob([answers.map(a => JSON.stringify(a)).join("\\n")], {{type: "application/json"}}));
  link.download = "answers.jsonl"; link.click();
}};
</script></body></html>
"""
_PAIR = """<div class="pair"><h2>Pair {number}</h2><div class="videos">
<figure><img src="{left}" alt="left video"><br><button id="pair-{number}-left" onclick="choose({number}, 'left')">This one (left)</button></figure>
<figure><img src="{right}" alt="right video"><br><button id="pair-{number}-right" onclick="choose({number}, 'right')">This one (right)</button></figure>
</div><p id="pair-{number}-status" class="done"></p></div>"""


def render_page(intention: str, pairs: Sequence[dict[str, Any]]) -> str:
    """The page asking "Which video is more <intention>?" about ``pairs`` (``pair``, ``left``, ``right``)."""
    body = "\n".join(
        _PAIR.format(number=int(pair["pair"]), left=html.escape(pair["left"]), right=html.escape(pair["right"]))
        for pair in pairs
    )
    question = f"Which video is more {html.escape(intention.strip())}?"
    return _PAGE.format(title=question, question=question, pairs=body)
