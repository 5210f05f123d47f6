"""How many bytes a gallery page takes per animation format, at what quality, and how long it takes to build.

Issue 29, item 6: the 48-skill HalfCheetah page was 18.5 MB of animated GIFs (~280 kB per 160 x 128,
51-frame animation), too big to mail. Two measurements of a committed model:

* **formats**: the first ``--skills`` skills are rendered as the gallery renders them (the frames are
  taken from the writer :func:`sb3_fog.evaluation.video.record_skill_video` feeds), and the same frames are
  encoded as a GIF (``--format gif``), H.264 MP4 at several constant rate factors (the gallery's
  default is :data:`sb3_fog.experiments.gallery.DEFAULT_CRF`), VP9 WebM and lossy animated WebP. Each file is
  decoded back and compared with the rendered frames (PSNR over all pixels, RGB), so that the bytes
  are compared at a stated quality.
* **pages**: the whole gallery (the run's 48 skills) with ``--format gif`` and with the default MP4:
  page bytes and wall time (rendering and rollouts dominate it; the CPU is named, and the load
  average shows how busy it was).

    MUJOCO_GL=egl python benchmarks/gallery_size.py models/halfcheetah_noflip_fog/model.zip \\
        --out benchmarks/results/gallery_size.json
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import imageio.v2 as imageio
import numpy as np
import torch as th
from common import cpu_model
from PIL import Image, ImageSequence

import sb3_fog.evaluation.video as video
from sb3_fog.experiments.gallery import AnimationSettings, build_gallery

MP4_SETTINGS = (
    (17, "medium"),
    (20, "medium"),
    (23, "medium"),
    (26, "medium"),
    (20, "veryslow"),
    (23, "veryslow"),
    (25, "veryslow"),
)
VP9_CRFS = (36, 42)
WEBP_QUALITIES = (40, 60, 80)


class FrameTap:
    """Wraps :func:`sb3_fog.evaluation.video.open_video_writer`: every file is written as before, and its frames kept."""

    def __init__(self, open_writer: Callable[..., Any]) -> None:
        self.open_writer = open_writer
        self.frames: list[list[np.ndarray]] = []

    def __call__(self, path: Path, fps: float, *args: Any, **kwargs: Any) -> Any:
        writer = self.open_writer(path, fps, *args, **kwargs)
        kept: list[np.ndarray] = []
        self.frames.append(kept)
        append = writer.append_data

        def append_data(frame: np.ndarray, *more: Any) -> None:
            kept.append(np.array(frame, copy=True))
            append(frame, *more)

        writer.append_data = append_data
        return writer


def psnr(decoded: np.ndarray, frames: np.ndarray, luma: bool = False) -> float:
    """Peak signal-to-noise ratio in dB of ``decoded`` against ``frames`` (uint8 RGB), over every pixel.

    :param luma: of the luma (BT.601 weights) only: the eye sees detail in brightness, and yuv420p
        video keeps full-resolution luma but quarter-resolution colour, which caps its RGB PSNR near 39 dB.
    """
    if decoded.shape != frames.shape:
        raise ValueError(f"decoded {decoded.shape} frames, rendered {frames.shape}")
    a, b = decoded.astype(np.float64), frames.astype(np.float64)
    if luma:
        weights = np.array([0.299, 0.587, 0.114])
        a, b = a @ weights, b @ weights
    mse = float(np.mean((a - b) ** 2))
    return 99.0 if mse == 0 else float(10 * np.log10(255.0**2 / mse))


def read_ffmpeg(path: Path, fps: float) -> np.ndarray:
    """Every frame of a video file (the reader's length is unknown: iterate, do not ``list()``)."""
    with imageio.get_reader(path, format="FFMPEG") as reader:
        return np.stack([frame for frame in reader])


def read_pillow(path: Path, fps: float) -> np.ndarray:
    """Every frame of a GIF or animated WebP, as RGB; a frame shown for n frame times is repeated n times
    (the encoders merge repeated frames into a longer one)."""
    frames = []
    with Image.open(path) as image:
        for frame in ImageSequence.Iterator(image):
            rgb = np.asarray(frame.convert("RGB"))  # loads the frame, and with it its duration
            repeats = max(1, round((frame.info.get("duration") or 1000 / fps) * fps / 1000))
            frames += [rgb] * repeats
    return np.stack(frames)


def encode_library(frames: np.ndarray, path: Path, fps: float, crf: int, preset: str) -> None:
    """``frames`` as the library writes them (GIF or H.264 MP4, :func:`sb3_fog.evaluation.video.open_video_writer`)."""
    writer = video.open_video_writer(path, fps, crf, preset)
    for frame in frames:
        writer.append_data(frame)
    writer.close()


def encode_vp9(frames: np.ndarray, path: Path, fps: float, crf: int) -> None:
    """``frames`` as VP9 WebM in constant quality mode (``-b:v 0``)."""
    writer = imageio.get_writer(
        path,
        format="FFMPEG",
        mode="I",
        fps=fps,
        codec="libvpx-vp9",
        quality=None,
        pixelformat="yuv420p",
        output_params=["-crf", str(crf), "-b:v", "0"],
    )
    for frame in frames:
        writer.append_data(frame)
    writer.close()


def encode_webp(frames: np.ndarray, path: Path, fps: float, quality: int) -> None:
    """``frames`` as a lossy animated WebP (Pillow, libwebp), looping forever."""
    images = [Image.fromarray(frame) for frame in frames]
    images[0].save(
        path,
        format="WEBP",
        save_all=True,
        append_images=images[1:],
        duration=round(1000 / fps),
        loop=0,
        quality=quality,
        method=6,
    )


def candidates() -> list[tuple[str, str, Callable[[np.ndarray, Path, float], None], Callable[[Path, float], np.ndarray]]]:
    """``(name, suffix, encode, decode)`` of every format and setting measured."""
    rows: list[tuple[str, str, Callable[[np.ndarray, Path, float], None], Callable[[Path, float], np.ndarray]]] = [
        ("gif", ".gif", lambda f, p, fps: encode_library(f, p, fps, video.DEFAULT_CRF, video.DEFAULT_PRESET), read_pillow)
    ]
    rows += [
        (
            f"mp4 h264 crf {crf} {preset}",
            ".mp4",
            lambda f, p, fps, crf=crf, preset=preset: encode_library(f, p, fps, crf, preset),
            read_ffmpeg,
        )
        for crf, preset in MP4_SETTINGS
    ]
    rows += [
        (f"webm vp9 crf {crf}", ".webm", lambda f, p, fps, crf=crf: encode_vp9(f, p, fps, crf), read_ffmpeg)
        for crf in VP9_CRFS
    ]
    rows += [(f"webp q {q}", ".webp", lambda f, p, fps, q=q: encode_webp(f, p, fps, q), read_pillow) for q in WEBP_QUALITIES]
    return rows


def measure_formats(model: str, n_skills: int, fps: float) -> dict[str, Any]:
    """Render ``n_skills`` skills as the gallery does and encode their frames in every candidate format."""
    tap = FrameTap(video.open_video_writer)
    video.open_video_writer = tap  # record_skill_video looks the writer up in its module at each call
    try:
        with tempfile.TemporaryDirectory() as folder:
            build_gallery(model, folder, n_skills=n_skills, settings=AnimationSettings(format="gif"), warn=print)
    finally:
        video.open_video_writer = tap.open_writer
    clips = [np.stack(frames) for frames in tap.frames]
    results: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as folder:
        for name, suffix, encode, decode in candidates():
            sizes, errors, luma_errors, seconds = [], [], [], []
            for index, frames in enumerate(clips):
                path = Path(folder) / f"{index}{suffix}"
                started = time.perf_counter()
                encode(frames, path, fps)
                seconds.append(time.perf_counter() - started)
                sizes.append(path.stat().st_size)
                decoded = decode(path, fps)
                errors.append(psnr(decoded, frames))
                luma_errors.append(psnr(decoded, frames, luma=True))
            results[name] = {
                "bytes_per_skill": float(np.mean(sizes)),
                "psnr_rgb_db": float(np.mean(errors)),
                "psnr_luma_db": float(np.mean(luma_errors)),
                "encode_s_per_skill": float(np.mean(seconds)),
            }
            print(
                f"{name:26s} {np.mean(sizes) / 1e3:6.1f} kB  RGB {np.mean(errors):4.1f} dB  "
                f"luma {np.mean(luma_errors):4.1f} dB  {np.mean(seconds):.2f} s"
            )
    return {
        "skills": n_skills,
        "frames_per_skill": len(clips[0]),
        "frame_size": list(clips[0].shape[1:3][::-1]),
        "fps": fps,
        "by_format": results,
    }


def measure_page(model: str, settings: AnimationSettings) -> dict[str, Any]:
    """Build the whole gallery with ``settings``: its bytes and wall time."""
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as folder:
        result = build_gallery(model, folder, settings=settings, warn=print)
        text = Path(result.path).read_text(encoding="utf-8")
    mp4 = settings.format == "mp4"
    record = {
        "format": settings.format,
        "crf": settings.crf if mp4 else None,
        "preset": settings.preset if mp4 else None,
        "skills": result.n_skills,
        "animations": result.n_animations,
        "page_bytes": result.size_bytes,
        "page_bytes_per_skill": result.size_bytes / result.n_skills,
        "seconds": result.seconds,
        "load_average_before": load,
        "video_elements": text.count("<video "),
    }
    print(json.dumps(record))
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("model", help="a model.zip of a run folder, e.g. models/halfcheetah_noflip_fog/model.zip")
    parser.add_argument("--skills", type=int, default=6, help="skills rendered for the format comparison")
    parser.add_argument("--no-pages", action="store_true", help="only the format comparison")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    th.set_num_threads(1)  # as sb3-fog gallery runs
    default = AnimationSettings()
    record: dict[str, Any] = {
        "cpu": cpu_model(),
        "model": args.model,
        "cpu_count": os.cpu_count(),
        "formats": measure_formats(args.model, args.skills, default.fps),
    }
    if not args.no_pages:
        record["pages"] = [measure_page(args.model, AnimationSettings(format="gif")), measure_page(args.model, default)]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=1) + "\n")


if __name__ == "__main__":
    main()
