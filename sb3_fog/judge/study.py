"""A study folder's layout: what participants may see (``public/``) and what they must not (the key, the answers).

::

    study/
      pairs.json          the key: which media file shows which model (never served)
      answers.jsonl       every participant's answers, one JSON object a line (never served)
      public/index.html   the questionnaire page
      public/media/       the GIFs, under random names that say nothing about the model
      public/media/index.html   an empty page, shown by static servers in place of a listing

Only ``public/`` is meant for participants: :func:`sb3_fog.judge.serve_questionnaire` serves the
page and the media files the key lists, and nothing else. A static server pointed at ``public/``
(``python -m http.server``, nginx, Apache) serves every file there; what it shows does not split the
media by model (tested with Python's ``http.server``):

- listings: every folder of ``public/`` has an ``index.html``, which such servers serve in place of
  a listing (a server set to list folders anyway would list ``media/``: random names, one date, one size);
  the page itself shows every GIF, in pairs of one of each model, in a random left/right order;
- names: 128 random bits each, drawn independently of the model;
- ``Last-Modified``, and the ``ETag`` that nginx and Apache derive from the time and the size: every
  file and folder of ``public/`` gets one modification and access time (whole seconds) once all is
  written (reading a file later moves its access time, which servers do not show);
- ``Content-Length``: every GIF is padded to one size by a comment block, which decoders skip;
- creation order (inode numbers, birth times, Apache's ``FileETag INode`` where configured): the
  GIFs are written in a random order of both models', not one model after the other.

What does not hold: the frames are the models' videos, so whoever decodes the files can still group
them by what they show (how the bodies move, how long an episode lasts before it ends, the
palette), as watching them can; and on the machine itself, the change times (``ctime``, which no
call can set, and no server shows) follow the order the timestamps were set in, that of the names.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

KEY_FILE = "pairs.json"
ANSWERS_FILE = "answers.jsonl"
PUBLIC_DIR = "public"
MEDIA_DIR = "media"
PAGE_FILE = "index.html"


def page_path(folder: str | Path) -> Path:
    """The questionnaire page of a study folder."""
    return Path(folder) / PUBLIC_DIR / PAGE_FILE


def media_dir(folder: str | Path) -> Path:
    """Where a study's media files are."""
    return Path(folder) / PUBLIC_DIR / MEDIA_DIR


def load_key(folder: str | Path) -> dict[str, Any]:
    """A study's key (``pairs.json``): the intention, the two model names and the pairs.

    :raises FileNotFoundError: the folder holds no exported study.
    """
    path = Path(folder) / KEY_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{folder} holds no exported study (no {KEY_FILE}): run sb3-fog judge export first")
    return json.loads(path.read_text(encoding="utf-8"))


def check_servable(folder: str | Path) -> None:
    """Raise ``FileNotFoundError`` unless ``folder`` holds a study of this layout, which can be served blind.

    Studies exported before ``public/`` existed named their videos after the models (``videos/fog_0.gif``)
    and kept the key beside the page: their answers can still be tallied, but they must not be served.
    """
    folder = Path(folder)
    load_key(folder)
    if not page_path(folder).is_file():
        old = " (an old export, whose video names give the models away: export it again)" if (folder / "videos").is_dir() else ""
        raise FileNotFoundError(f"{folder} has no {PUBLIC_DIR}/{PAGE_FILE}{old}")


def pair_media(key: dict[str, Any]) -> set[str]:
    """The media files (paths relative to ``public/``) the key's pairs show."""
    return {pair[side] for pair in key["pairs"] for side in ("left", "right")}
