"""``sb3-fog gallery``: one self-contained HTML page of a run's skills, checked as text and in headless Chromium."""

from __future__ import annotations

import base64
import io
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from sb3_fog.evaluation import evaluate_skills, rollout_skills
from sb3_fog.experiments.builders import eval_seed
from sb3_fog.experiments.cli import main
from sb3_fog.experiments.gallery import AnimationSettings, GalleryError, evaluation_env, load_run_model, render_env_factory
from sb3_fog.experiments.runner import load_run_config

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
TINY = CONFIGS / "tiny_point.yaml"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
HOSTILE = "<script>alert('description')</script>"
HOSTILE_FOLDER = "<img src=x onerror=alert(1)>"  # a run folder's name is shown on the page too
CHEETAH = [  # tiny_point's budget and networks on HalfCheetah: 2 epochs of 8 x 20 steps, preset-normalised states
    "--set",
    "name=tiny_cheetah",
    "--set",
    "env.id=sb3_fog/HalfCheetah-v0",
    "--set",
    "env.kwargs={max_episode_steps: 20}",
    "--set",
    "env.skill_dim=4",
    "--set",
    "env.state_normalization=preset",
    "--set",
    "score.name=halfcheetah_not_flipped",
    "--set",
    "score.kwargs={}",
    "--set",
    "eval.region=null",
    "--set",
    "eval.every=160",
    "--set",
    "epochs=2",
    "--set",
    "algo_kwargs.learning_starts=100",
]
TINY_PAGE = ["--skills", "3", "--frames", "5", "--width", "64", "--fps", "5"]  # 6 frames of 64 x 48 per skill


class Page(HTMLParser):
    """The parts of a page the tests read: images, videos, cards and section ids."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.images: list[dict[str, str | None]] = []
        self.videos: list[dict[str, str | None]] = []
        self.cards: list[str | None] = []
        self.ids: set[str] = set()
        self.tags: set[str] = set()
        self.feed(text)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        attributes = dict(attrs)
        self.tags.add(tag)
        if attributes.get("id"):
            self.ids.add(str(attributes["id"]))
        if tag == "img":
            self.images.append(attributes)
        if tag == "video":
            self.videos.append(attributes)
        if tag == "figure" and "card" in (attributes.get("class") or "").split():
            self.cards.append(attributes.get("data-skill"))


@pytest.fixture(scope="module")
def cheetah_run(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("runs") / "cheetah"
    assert main(["train", str(TINY), "--out", str(run), *CHEETAH]) == 0
    return run


@pytest.fixture(scope="module")
def point_run(tmp_path_factory) -> Path:
    run = tmp_path_factory.mktemp("runs") / HOSTILE_FOLDER
    assert main(["train", str(TINY), "--out", str(run), "--set", f"description={HOSTILE}", "--set", "epochs=2"]) == 0
    return run


@pytest.fixture(scope="module")
def cheetah_page(cheetah_run, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("gallery")
    assert main(["gallery", str(cheetah_run / "model.zip"), "--out", str(out), *TINY_PAGE]) == 0
    return out / "index.html"


@pytest.fixture(scope="module")
def cheetah_gif_page(cheetah_run, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("gallery_gif")
    assert main(["gallery", str(cheetah_run / "model.zip"), "--out", str(out), *TINY_PAGE, "--format", "gif"]) == 0
    return out / "index.html"


@pytest.fixture(scope="module")
def point_page(point_run, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("gallery")
    assert main(["gallery", str(point_run / "model.zip"), "--out", str(out)]) == 0  # the run's 8 skills
    return out / "index.html"


def decoded(uri: str) -> bytes:
    return base64.b64decode(uri.split(",", 1)[1])


def video_frames(uri: str, folder: Path) -> np.ndarray:
    """The frames of an embedded MP4 (imageio's ffmpeg reader wants a file)."""
    path = folder / "animation.mp4"
    path.write_bytes(decoded(uri))
    return iio.imread(path, plugin="FFMPEG")


def animation_bytes(page: Path) -> int:
    """The bytes of a page's animations, as embedded (base64)."""
    return sum(len(uri) for uri in re.findall(r'class="anim" src="(data:[^"]+)"', page.read_text(encoding="utf-8")))


def test_one_card_per_skill_with_its_animation_trajectory_and_score(cheetah_page, tmp_path):
    text = cheetah_page.read_text(encoding="utf-8")
    page = Page(text)
    assert page.cards == ["0", "1", "2"]
    assert list(cheetah_page.parent.iterdir()) == [cheetah_page]  # one file: every image is embedded
    assert all(str(image["src"]).startswith("data:image/") for image in page.images)
    assert not [image for image in page.images if image.get("class") == "anim"]
    # the animations are H.264 MP4 videos that play by themselves, looping, muted (or browsers block autoplay)
    animations = page.videos
    assert len(animations) == 3 and all(str(a["src"]).startswith("data:video/mp4;base64,") for a in animations)
    assert all({"autoplay", "loop", "muted", "playsinline"} <= set(a) and a.get("class") == "anim" for a in animations)
    # 20 steps, at most 5 frames: every 4th step (and the first), 64 x 48 pixels (44 and the colour bar)
    frames = video_frames(str(animations[0]["src"]), tmp_path)
    assert frames.shape == (6, 48, 64, 3)
    assert (animations[0]["width"], animations[0]["height"]) == ("64", "48")
    assert sum(image.get("class") == "trajectory" for image in page.images) == 3
    assert sum(image.get("class") == "score" for image in page.images) == 3
    assert "animations-missing" not in page.ids
    # header: method, env, steps and the run's headline metrics; the skill vector is the caption
    assert "fog on sb3_fog/HalfCheetah-v0 · 320 env steps" in text and "flip percentage" in text
    assert text.count('class="skill">z = (') == 3
    # the curves of eval/evaluations.jsonl (two evaluations, at 160 and 320 steps)
    assert {"skills", "curves", "overview"} <= page.ids and 'data-metric="state_coverage"' in text
    assert "script" not in page.tags


def without_animations(text: str) -> str:
    """A page with its animation elements and its time stamp cut out."""
    text = re.sub(r'<video class="anim".*?</video>|<img class="anim"[^>]*>', "", text)
    return re.sub(r"\d{4}-\d\d-\d\d \d\d:\d\d UTC", "", text)


def test_format_gif_embeds_the_same_frames_as_gifs_and_the_page_is_otherwise_the_same(
    cheetah_page, cheetah_gif_page, tmp_path
):
    gif_text = cheetah_gif_page.read_text(encoding="utf-8")
    gifs = [image for image in Page(gif_text).images if image.get("class") == "anim"]
    assert len(gifs) == 3 and all(str(a["src"]).startswith("data:image/gif;base64,") for a in gifs)
    assert not Page(gif_text).videos
    for gif, video in zip(gifs, Page(cheetah_page.read_text(encoding="utf-8")).videos, strict=True):
        frames = iio.imread(io.BytesIO(decoded(str(gif["src"]))), plugin="pillow", index=None)[..., :3]
        again = video_frames(str(video["src"]), tmp_path)
        assert frames.shape == again.shape == (6, 48, 64, 3)
        # the same rendered frames: H.264 (yuv420p, lossy) stays close to the GIF's nearly exact colours
        assert np.abs(frames.astype(float) - again.astype(float)).mean() < 8
    # labels, captions, metrics, trajectories, scores and curves: the same, byte for byte
    assert without_animations(gif_text) == without_animations(cheetah_page.read_text(encoding="utf-8"))


def test_the_mp4_page_takes_far_fewer_bytes_per_skill_than_the_gif_page(cheetah_page, cheetah_gif_page):
    # the same 3 x 6 frames; on the 160 x 128, 51-frame default a skill takes ~10x fewer (benchmarks/gallery_size.py)
    assert animation_bytes(cheetah_page) < 0.5 * animation_bytes(cheetah_gif_page)
    assert cheetah_page.stat().st_size < cheetah_gif_page.stat().st_size


def test_animation_settings_refuse_unknown_formats_and_encoder_settings():
    for bad in ({"format": "webm"}, {"crf": 52}, {"preset": "fastest"}):
        with pytest.raises(GalleryError):
            AnimationSettings(**bad)


def test_the_animations_replay_the_evaluation_rollouts(cheetah_run):
    # a preset-normalised policy must see normalised states in its render env too, or it acts otherwise
    config = load_run_config(cheetah_run)
    model = load_run_model(cheetah_run / "model.zip", config)
    env = evaluation_env(config)
    seed = eval_seed(config)
    evaluation = evaluate_skills(model, env, n_skills=2, seed=seed)
    render_env = render_env_factory(env, config, AnimationSettings(width=32))()
    replayed = rollout_skills(model, render_env, np.stack([t.skill for t in evaluation.trajectories]), seed=seed)
    for original, again in zip(evaluation.trajectories, replayed, strict=True):
        np.testing.assert_allclose(again.states, original.states)
    render_env.close()
    env.close()


def test_an_env_that_cannot_render_gets_a_page_without_animations_and_a_warning(point_page, capsys):
    text = point_page.read_text(encoding="utf-8")
    page = Page(text)
    assert page.cards == [str(index) for index in range(8)]  # the run's eval.n_skills
    assert "animations-missing" in page.ids and "cannot render rgb_array frames" in text
    assert text.count('class="missing"') == 8 and not [image for image in page.images if image.get("class") == "anim"]
    assert sum(image.get("class") == "trajectory" for image in page.images) == 8


def test_config_text_and_folder_names_are_escaped(point_page):
    text = point_page.read_text(encoding="utf-8")
    assert HOSTILE not in text and "&lt;script&gt;alert(&#x27;description&#x27;)&lt;/script&gt;" in text
    assert HOSTILE_FOLDER not in text and "&lt;img src=x onerror=alert(1)&gt;" in text
    assert "script" not in Page(text).tags


def test_a_gl_backend_that_cannot_start_still_gives_the_page(cheetah_run, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")
    assert main(["gallery", str(cheetah_run / "model.zip"), "--out", str(tmp_path), "--skills", "1"]) == 0
    assert "warning: animations skipped (RenderingBackendError" in capsys.readouterr().err
    text = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert "animations-missing" in Page(text).ids and Page(text).cards == ["0"]


@pytest.mark.parametrize(
    "make, extra, message",
    [
        (lambda tmp, runs: tmp / "missing.zip", [], "model file not found"),
        (lambda tmp, runs: tmp, [], "a folder: pass its model.zip"),
        (lambda tmp, runs: _write(tmp / "model.zip", b"not a zip"), [], "not a zip file"),
        (lambda tmp, runs: _copy(runs[0] / "model.zip", tmp / "model.zip"), [], "config.yaml not found"),
        # a HalfCheetah model in the point run's folder
        (
            lambda tmp, runs: _foreign_model(tmp, model_run=runs[0], config_run=runs[1]),
            [],
            "is the model from this run folder?",
        ),
        (lambda tmp, runs: runs[0] / "model.zip", ["--skills", "0"], "need at least one skill"),
        (lambda tmp, runs: runs[0] / "model.zip", ["--width", "8"], "width >= 16"),
        (lambda tmp, runs: runs[0] / "model.zip", ["--format", "webm"], "invalid choice: 'webm'"),
    ],
)
def test_bad_input_is_one_clear_line(cheetah_run, point_run, tmp_path, capsys, make, extra, message):
    model = make(tmp_path, (cheetah_run, point_run))
    with pytest.raises(SystemExit) as exit_info:
        main(["gallery", str(model), "--out", str(tmp_path / "out"), *extra])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and message in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _copy(source: Path, target: Path) -> Path:
    shutil.copyfile(source, target)
    return target


def _foreign_model(folder: Path, model_run: Path, config_run: Path) -> Path:
    _copy(config_run / "config.yaml", folder / "config.yaml")
    return _copy(model_run / "model.zip", folder / "model.zip")


def problems_on_load(browser, path: Path) -> tuple[list[str], list[int], int, int, list[list[float]]]:
    """Open ``path``: console errors, page errors and dialogs; image widths; cards; curves; per video, its
    width and current time once it has played a while (an H.264 the browser cannot decode never gets there)."""
    page = browser.new_page()
    problems: list[str] = []
    page.on("console", lambda message: problems.append(message.text) if message.type == "error" else None)
    page.on("pageerror", lambda error: problems.append(str(error)))
    page.on("dialog", lambda dialog: (problems.append(f"dialog: {dialog.message}"), dialog.dismiss()))
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    widths = page.evaluate("Array.from(document.images).map(image => image.complete ? image.naturalWidth : 0)")
    cards, curves = page.locator("figure.card").count(), page.locator("#curves figure.curve").count()
    if page.locator("video.anim").count():
        page.wait_for_function(
            "Array.from(document.querySelectorAll('video.anim')).every(v => v.readyState >= 2 && v.currentTime > 0.2)",
            timeout=20_000,
        )
    videos = page.evaluate("Array.from(document.querySelectorAll('video.anim')).map(v => [v.videoWidth, v.currentTime])")
    page.close()
    return problems, widths, cards, curves, videos


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")
def test_the_pages_load_in_headless_chromium(cheetah_page, point_page):
    playwright = pytest.importorskip("playwright.sync_api")
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=CHROMIUM,
            headless=True,
            args=[
                "--no-sandbox",
                "--disable-gpu",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--no-first-run",
            ],
        )
        for path, n_cards, n_videos in ((cheetah_page, 3, 3), (point_page, 8, 0)):
            problems, widths, cards, curves, videos = problems_on_load(browser, path)
            assert problems == [] and cards == n_cards and curves > 0
            assert len(widths) >= 2 * n_cards and min(widths) > 0  # every image decoded
            assert len(videos) == n_videos and all(width == 64 and time > 0 for width, time in videos)  # they play
        browser.close()


def test_the_page_labels_its_metrics_as_a_reevaluation_and_says_why_they_differ(point_run, tmp_path):
    import html
    import json

    from sb3_fog.evaluation.reevaluation import cpu_name

    run = tmp_path / "run"
    shutil.copytree(point_run, run)

    def page(name: str, *extra: str) -> str:
        assert main(["gallery", str(run / "model.zip"), "--out", str(tmp_path / name), *extra]) == 0
        return (tmp_path / name / "index.html").read_text(encoding="utf-8")

    same = page("same")
    assert f"this page, re-evaluated on {html.escape(cpu_name())}" in same
    assert "computed on the machine it trained on" in same
    assert 'id="reevaluation-note"' not in same  # the machine the run trained on: its own numbers again
    assert "not those of the run&#x27;s final evaluation" in page("other_seed", "--seed", "12345")
    report = json.loads((run / "metrics.json").read_text())
    report["metrics"]["state_coverage"] += 5  # as another CPU's rounding could have it
    (run / "metrics.json").write_text(json.dumps(report))
    assert "floating point rounds differently on another CPU" in page("changed")
