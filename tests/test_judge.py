"""The human-judge kit: export a study, click in headless Chromium, tally the answers."""

import json
import shutil
import time

import gymnasium as gym
import pytest
from conftest import tiny_fog

from sb3_fog import FoGWrapper
from sb3_fog.judge import export_questionnaire, serve_questionnaire, tally

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def render_env():
    return gym.make("sb3_fog/HalfCheetah-v0", render_mode="rgb_array", max_episode_steps=6, width=64, height=48)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    models = {name: tiny_fog(FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=2)) for name in ("FoG", "METRA")}
    return export_questionnaire(models, render_env, tmp_path_factory.mktemp("study"), "twisted", n_pairs=2, seed=0)


def test_export_writes_videos_page_and_a_hidden_key(study):
    key = json.loads((study.folder / "pairs.json").read_text())
    assert key["models"] == ["FoG", "METRA"] and len(key["pairs"]) == 2
    for pair in key["pairs"]:
        assert {pair["left_model"], pair["right_model"]} == {"FoG", "METRA"}
        assert (study.folder / pair["left"]).stat().st_size > 0 and (study.folder / pair["right"]).exists()
    page = study.page.read_text()
    assert "Which video is more twisted?" in page and "METRA" not in page and "FoG" not in page


def test_tally_counts_choices_per_model(study, tmp_path):
    answers = tmp_path / "answers.jsonl"
    left_model = study.pairs[0]["left_model"]
    other = "METRA" if left_model == "FoG" else "FoG"
    rows = [{"pair": 0, "choice": "left", "participant": "a"}, {"pair": 0, "choice": "right", "participant": "b"},
            {"pair": 0, "choice": "left", "participant": "b"}]
    answers.write_text("\n".join(json.dumps(r) for r in rows))
    result = tally(study.folder, answers)
    assert result["answers"] == 3 and result["chosen"][left_model] == 2 and result["chosen"][other] == 1
    assert result["per_participant"]["b"] == {left_model: 1, other: 1}


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")
def test_a_click_in_headless_chromium_is_recorded_and_tallied(study):
    playwright = pytest.importorskip("playwright.sync_api")
    server, url = serve_questionnaire(study.folder)
    try:
        with playwright.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=[
                "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--no-first-run"])
            page = browser.new_page()
            page.goto(url)
            page.click("#pair-1-right")
            page.wait_for_function("document.getElementById('status').textContent === 'saved'", timeout=10_000)
            browser.close()
    finally:
        server.shutdown()
    deadline = time.time() + 5
    while not (study.folder / "answers.jsonl").exists() and time.time() < deadline:
        time.sleep(0.1)
    result = tally(study.folder)
    assert result["answers"] == 1
    assert result["chosen"][study.pairs[1]["right_model"]] == 1
