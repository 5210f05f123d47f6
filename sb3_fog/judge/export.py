"""Export a study: random skill GIFs of two models under anonymous names, the random pairs and the page."""

from __future__ import annotations

import json
import os
import secrets
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sb3_fog.evaluation import Predictor
from sb3_fog.evaluation.video import EnvSource, record_skill_video
from sb3_fog.judge.page import render_page
from sb3_fog.judge.study import ANSWERS_FILE, KEY_FILE, MEDIA_DIR, PAGE_FILE, PUBLIC_DIR, media_dir, page_path
from sb3_fog.skills import SkillSpace

_GIF_TRAILER = b";"
#: The fewest bytes :func:`pad_gif` adds: a comment of 3 bytes, or of 5 and more.
_MIN_PADDING = 5
#: What a static server shows for a folder of ``public/`` instead of listing it.
_PLACEHOLDER_PAGE = (
    '<!doctype html>\n<html lang="en"><head><meta charset="utf-8"><title>Study</title></head><body></body></html>\n'
)


@dataclass
class Questionnaire:
    """An exported study: its folder, the page, and the hidden key of the pairs."""

    folder: Path
    page: Path
    pairs: list[dict[str, Any]]


def anonymous_name(taken: set[str]) -> str:
    """A media file name that says nothing of its model or skill (128 random bits) and is not in ``taken``."""
    while True:
        name = f"{MEDIA_DIR}/{secrets.token_hex(16)}.gif"
        if name not in taken:
            taken.add(name)
            return name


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

    The GIFs go to ``out/public/media/`` under random names, the page to ``out/public/index.html``
    and the key (which file shows which model) to ``out/pairs.json``, outside what is served. The
    GIFs are written in a random order of both models' and made alike for a static server
    (:func:`blind_public`: one size, one timestamp, no folder listings; :mod:`sb3_fog.judge.study`
    says what that covers).

    :param models: exactly two models by name, e.g. ``{"FoG": fog, "METRA": metra}``.
    :param env_source: what renders the videos (an env id, a spec or a factory, as
        :func:`sb3_fog.evaluation.video.record_skill_video` takes).
    :param out: the study's folder.
    :param intention: the adjective or phrase asked about ("twisted", "running").
    :param n_pairs: pairs (the paper: 10 skills of each method, paired at random).
    :param skill_space: the models' skills; by default the first model's ``skill_space``.
    :param seed: seed of the skills, the pairing, the left/right order and the order the GIFs are written in.
    :param fps: video frame rate.
    :param render_kwargs: ``gym.make`` arguments of the render env.
    :raises FileExistsError: ``out`` holds answers to an earlier export (its key would be lost).
    """
    if len(models) != 2:
        raise ValueError(f"a study compares exactly two models, got {list(models)}")
    if n_pairs < 1 or not intention.strip():
        raise ValueError("need n_pairs >= 1 and an intention to ask about")
    folder = Path(out)
    if (folder / ANSWERS_FILE).exists():
        raise FileExistsError(f"{folder / ANSWERS_FILE} holds answers to the study exported there: export into another folder")
    media = media_dir(folder)
    media.mkdir(parents=True, exist_ok=True)
    for stale in media.glob("*.gif"):  # of an earlier export into this folder
        stale.unlink()
    rng = np.random.default_rng(seed)
    names = list(models)
    space = skill_space or models[names[0]].skill_space
    skills = {name: space.evaluation_skills(n_pairs, rng) for name in names}
    taken: set[str] = set()
    videos = {name: [anonymous_name(taken) for _ in range(n_pairs)] for name in names}
    pairs = _pairs(videos, names, n_pairs, rng)
    # One model after the other would order the files' creation (inode numbers, birth times, and the
    # times themselves until they are reset) by model: the videos are written in a random order instead.
    jobs = [(name, index) for name in names for index in range(n_pairs)]
    for job in rng.permutation(len(jobs)):
        name, index = jobs[job]
        record_skill_video(
            models[name],
            env_source,
            skills[name][index][None],
            folder / PUBLIC_DIR / videos[name][index],
            fps=fps,
            max_skills=1,
            render_kwargs=render_kwargs,
            skill_space=space,
            seed=seed + index,
        )
    key = {"intention": intention, "models": names, "pairs": pairs}
    (folder / KEY_FILE).write_text(json.dumps(key, indent=2), encoding="utf-8")
    page = page_path(folder)
    page.write_text(render_page(intention, pairs), encoding="utf-8")
    blind_public(folder / PUBLIC_DIR, [folder / PUBLIC_DIR / file for files in videos.values() for file in files])
    return Questionnaire(folder, page, pairs)


def _pairs(videos: dict[str, list[str]], names: list[str], n_pairs: int, rng: np.random.Generator) -> list[dict[str, Any]]:
    """Each of the first model's videos with a random one of the second's, in a random left/right order."""
    order_b = rng.permutation(n_pairs)
    pairs = []
    for number in range(n_pairs):
        first, second = videos[names[0]][number], videos[names[1]][order_b[number]]
        swap = bool(rng.integers(2))
        left, right = (second, first) if swap else (first, second)
        pairs.append(
            {
                "pair": number,
                "left": left,
                "right": right,
                "left_model": names[1] if swap else names[0],
                "right_model": names[0] if swap else names[1],
            }
        )
    return pairs


def blind_public(public: Path, media: list[Path]) -> None:
    """Leave nothing in ``public/`` that a static server would show and that tells the models apart.

    Every media file is padded to one size and every folder given a placeholder page in place of a
    listing; then every file and folder gets one timestamp (``Last-Modified``, and the ``ETag`` that
    servers such as nginx derive from the time and the size, are then the same for all media).

    :param public: the served folder.
    :param media: its media files (GIFs).
    """
    size = max(path.stat().st_size for path in media) + _MIN_PADDING
    for path in sorted(media):  # by the random names, as everything else here
        path.write_bytes(pad_gif(path.read_bytes(), size))
    for folder in (public, *(path for path in public.rglob("*") if path.is_dir())):
        if not (folder / PAGE_FILE).exists():
            (folder / PAGE_FILE).write_text(_PLACEHOLDER_PAGE, encoding="utf-8")
    # Whole seconds, as HTTP dates have them; sorted paths: the random names, so that the change
    # times utime leaves (which cannot be set) follow no model either.
    stamp = time.time_ns() // 1_000_000_000 * 1_000_000_000
    for path in sorted(public.rglob("*")):
        os.utime(path, ns=(stamp, stamp))
    os.utime(public, ns=(stamp, stamp))


def pad_gif(data: bytes, size: int) -> bytes:
    """The GIF ``data`` grown to exactly ``size`` bytes by a comment block before its trailer.

    Decoders skip comment extensions, so the frames stay as they were. A comment takes 3 bytes, or 5
    and more (never 1, 2 or 4), hence ``size >= len(data) +`` :data:`_MIN_PADDING`.

    :param data: a GIF file's bytes.
    :param size: the length wanted.
    :raises ValueError: ``data`` is not a GIF, or ``size`` leaves less than :data:`_MIN_PADDING` bytes.
    """
    if data[:6] not in (b"GIF87a", b"GIF89a") or data[-1:] != _GIF_TRAILER:
        raise ValueError("not a GIF file (a GIF87a/GIF89a header and a trailer)")
    if size - len(data) < _MIN_PADDING:
        raise ValueError(f"a GIF grows by at least {_MIN_PADDING} bytes, asked for {size - len(data)}")
    left = size - len(data) - 3  # the comment's introducer, label and terminator
    blocks = bytearray()
    while left:
        length = min(255, left - 1)  # a sub-block of n bytes takes n + 1
        if left - (length + 1) == 1:  # a single byte left over would fit no sub-block
            length -= 1
        blocks += bytes([length]) + b" " * length
        left -= length + 1
    # Comment extensions are GIF89a's; 89a is a superset of 87a, so only the header's version changes.
    return b"GIF89a" + data[6:-1] + b"\x21\xfe" + bytes(blocks) + b"\x00" + _GIF_TRAILER
