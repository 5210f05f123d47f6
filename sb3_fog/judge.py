"""Human-judge kit: which of two models' skills looks more like an intention? (paper: Humanoid, Puppet)

The paper asks people to compare random pairs of skill videos of FoG and METRA ("which video is
more twisted?"). This module exports such a study and reads it back:

1. :func:`export_questionnaire`: ``n_pairs`` random skills of each model, one GIF each, paired at
   random with a random left/right order; ``pairs.json`` keeps which model is which (do not show it
   to participants); ``index.html`` is a self-contained page with the question and two buttons per
   pair;
2. :func:`serve_questionnaire`: serves the folder on this machine; each click is POSTed to
   ``/answer`` and appended to ``answers.jsonl`` (the page also keeps the answers and offers them
   as a download, for when it is opened without the server);
3. :func:`tally`: the share of choices for each model.

Command line: ``python -m sb3_fog.judge export|serve|tally ...``.
"""

from __future__ import annotations

import argparse
import html
import json
import threading
from collections import Counter
from dataclasses import dataclass
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import numpy as np

from sb3_fog.evaluation import Predictor
from sb3_fog.skills import SkillSpace
from sb3_fog.video import EnvSource, record_skill_video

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
<p>For each pair, click the video that shows it more. Participant: <input id="participant" value="anonymous"></p>
{pairs}
<p><button id="download">Download my answers</button> <span id="status"></span></p>
<script>
const answers = JSON.parse(localStorage.getItem("sb3_fog_answers") || "[]");
function choose(pair, side) {{
  const answer = {{pair: pair, choice: side, participant: document.getElementById("participant").value,
                   time: new Date().toISOString()}};
  answers.push(answer);
  localStorage.setItem("sb3_fog_answers", JSON.stringify(answers));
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


@dataclass
class Questionnaire:
    """An exported study: its folder, the page, and the hidden key of the pairs."""

    folder: Path
    page: Path
    pairs: list[dict[str, Any]]


def export_questionnaire(
    models: dict[str, Predictor],
    env_source: EnvSource,
    out: str | Path,
    intention: str,
    n_pairs: int = 10,
    skill_space: SkillSpace | None = None,
    seed: int = 0,
    fps: float = 30,
    render_kwargs: dict[str, Any] | None = None,
) -> Questionnaire:
    """Export ``n_pairs`` random video pairs of two models and the questionnaire page.

    :param models: exactly two models by name, e.g. ``{"FoG": fog, "METRA": metra}``.
    :param env_source: what renders the videos (an env id, a spec or a factory, as
        :func:`sb3_fog.video.record_skill_video` takes).
    :param out: the study's folder.
    :param intention: the adjective or phrase asked about ("twisted", "running").
    :param n_pairs: pairs (the paper: 10 skills of each method, paired at random).
    :param skill_space: the models' skills; by default the first model's ``skill_space``.
    :param seed: seed of the skills, the pairing and the left/right order.
    :param fps: video frame rate.
    :param render_kwargs: ``gym.make`` arguments of the render env.
    """
    if len(models) != 2:
        raise ValueError(f"a study compares exactly two models, got {list(models)}")
    if n_pairs < 1 or not intention.strip():
        raise ValueError("need n_pairs >= 1 and an intention to ask about")
    folder = Path(out)
    (folder / "videos").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    names = list(models)
    space = skill_space or models[names[0]].skill_space
    videos: dict[str, list[str]] = {}
    for name in names:
        skills = space.evaluation_skills(n_pairs, rng)
        videos[name] = []
        for index, skill in enumerate(skills):
            path = folder / "videos" / f"{_slug(name)}_{index}.gif"
            record_skill_video(models[name], env_source, skill[None], path, fps=fps, max_skills=1,
                               render_kwargs=render_kwargs, skill_space=space, seed=seed + index)
            videos[name].append(path.relative_to(folder).as_posix())
    order_b = rng.permutation(n_pairs)
    pairs = []
    for number in range(n_pairs):
        first, second = videos[names[0]][number], videos[names[1]][order_b[number]]
        swap = bool(rng.integers(2))
        left, right = (second, first) if swap else (first, second)
        pairs.append({"pair": number, "left": left, "right": right,
                      "left_model": names[1] if swap else names[0], "right_model": names[0] if swap else names[1]})
    (folder / "pairs.json").write_text(json.dumps({"intention": intention, "models": names, "pairs": pairs}, indent=2))
    body = "\n".join(_PAIR.format(number=p["pair"], left=html.escape(p["left"]), right=html.escape(p["right"])) for p in pairs)
    question = f"Which video is more {html.escape(intention.strip())}?"
    page = folder / "index.html"
    page.write_text(_PAGE.format(title=question, question=question, pairs=body))
    return Questionnaire(folder, page, pairs)


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name).lower()


class _StudyHandler(SimpleHTTPRequestHandler):
    answers: Path

    def log_message(self, *args: Any) -> None:  # quiet: a study runs for hours
        pass

    def do_POST(self) -> None:  # noqa: N802 (http.server's naming)
        if self.path.rstrip("/").split("/")[-1] != "answer":
            self.send_error(404)
            return
        try:
            answer = json.loads(self.rfile.read(int(self.headers.get("Content-Length", 0))))
            if answer.get("choice") not in ("left", "right") or not isinstance(answer.get("pair"), int):
                raise ValueError("an answer needs an integer 'pair' and a 'choice' of 'left' or 'right'")
        except (ValueError, json.JSONDecodeError) as error:
            self.send_error(400, str(error))
            return
        with self.answers.open("a") as file:
            file.write(json.dumps(answer) + "\n")
        self.send_response(204)
        self.end_headers()


def serve_questionnaire(folder: str | Path, host: str = "127.0.0.1", port: int = 0) -> tuple[ThreadingHTTPServer, str]:
    """Serve a study folder in a background thread; answers are appended to ``answers.jsonl``.

    :return: the server (call ``shutdown()``) and the page's URL.
    """
    folder = Path(folder)
    if not (folder / "index.html").exists():
        raise FileNotFoundError(f"{folder} has no index.html: export a questionnaire first")
    handler = type("StudyHandler", (_StudyHandler,), {"answers": folder / "answers.jsonl"})
    server = ThreadingHTTPServer((host, port), partial(handler, directory=str(folder)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://{host}:{server.server_address[1]}/index.html"


def tally(folder: str | Path, answers: str | Path | None = None) -> dict[str, Any]:
    """Count the choices: how often each model's video was chosen, overall and per participant."""
    folder = Path(folder)
    key = json.loads((folder / "pairs.json").read_text())
    by_number = {p["pair"]: p for p in key["pairs"]}
    path = Path(answers) if answers else folder / "answers.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.exists() else []
    chosen: Counter[str] = Counter()
    per_participant: dict[str, Counter[str]] = {}
    for row in rows:
        pair = by_number.get(row["pair"])
        if pair is None:
            raise ValueError(f"answer for unknown pair {row['pair']} in {path}")
        model = pair[f"{row['choice']}_model"]
        chosen[model] += 1
        per_participant.setdefault(row.get("participant", "anonymous"), Counter())[model] += 1
    total = sum(chosen.values())
    return {
        "intention": key["intention"],
        "answers": total,
        "chosen": {name: chosen[name] for name in key["models"]},
        "share": {name: (chosen[name] / total if total else float("nan")) for name in key["models"]},
        "per_participant": {who: dict(counts) for who, counts in per_participant.items()},
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sb3_fog.judge", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    export = commands.add_parser("export", help="videos of two saved models + the questionnaire page")
    export.add_argument("--model", nargs=2, action="append", metavar=("NAME", "PATH"), required=True,
                        help="twice: a name and a saved FoG/METRA model")
    export.add_argument("--env", required=True)
    export.add_argument("--intention", required=True)
    export.add_argument("--pairs", type=int, default=10)
    export.add_argument("--out", required=True)
    export.add_argument("--seed", type=int, default=0)
    serve = commands.add_parser("serve", help="serve a study and collect answers")
    serve.add_argument("folder")
    serve.add_argument("--port", type=int, default=8000)
    count = commands.add_parser("tally", help="count a study's answers")
    count.add_argument("folder")
    args = parser.parse_args(argv)
    if args.command == "export":
        from sb3_fog.fog import FoG

        models = {name: FoG.load(path, device="cpu") for name, path in args.model}
        study = export_questionnaire(models, args.env, args.out, args.intention, args.pairs, seed=args.seed)
        print(f"wrote {study.page} ({len(study.pairs)} pairs); serve it with: python -m sb3_fog.judge serve {args.out}")
    elif args.command == "serve":
        server, url = serve_questionnaire(args.folder, port=args.port)
        print(f"questionnaire at {url}; answers go to {Path(args.folder) / 'answers.jsonl'}; Ctrl-C to stop")
        try:
            threading.Event().wait()
        except KeyboardInterrupt:
            server.shutdown()
    else:
        print(json.dumps(tally(args.folder), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
