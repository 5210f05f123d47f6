"""sb3-fog report --skills: the final skills of every run, re-evaluated from its model, methods down and seeds across."""

import shutil

import numpy as np
import pytest
from matplotlib.image import imread

from sb3_fog.experiments.cli import main
from sb3_fog.experiments.loading import load_config
from sb3_fog.experiments.report import ReportError, collect_reports, group_reports, write_report
from sb3_fog.experiments.runner import evaluate_run_folder, train
from sb3_fog.experiments.skills_grid import skills_grid


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory):
    """FoG seeds 0 and 1 and METRA seed 0 of configs/tiny_point.yaml, without periodic evaluations."""
    root = tmp_path_factory.mktemp("runs")
    for method, seed in (("fog", 0), ("fog", 1), ("metra", 0)):
        config = load_config(
            "configs/tiny_point.yaml", overrides=[f"method={method}", f"seed={seed}", "epochs=2", "eval.every=0", "checkpoint_every=0"]
        )
        train(config, root / f"{method}-seed{seed}")
    return root


def test_one_panel_per_run_and_seed_with_random_actions_first(tiny_runs, tmp_path):
    groups = group_reports(collect_reports(tiny_runs)[0])
    path = skills_grid(groups, tmp_path / "skills.png")
    image = imread(path)
    # 3 rows (random, fog, metra) of 2 seeds at 3.6 inches and 80 dpi each: taller than wide, by 3:2
    assert image.shape[0] == pytest.approx(3 * 3.6 * 80, abs=2) and image.shape[1] == pytest.approx(2 * 3.6 * 80, abs=2)


def test_panels_are_the_runs_final_evaluation(tiny_runs):
    # the grid re-evaluates each model as its final evaluation did: on this machine, the same numbers
    config, model, evaluation = evaluate_run_folder(tiny_runs / "fog-seed0")
    recorded = collect_reports(tiny_runs / "fog-seed0")[0][0]["metrics"]
    assert evaluation.state_coverage == recorded["state_coverage"]
    assert evaluation.region_share == pytest.approx(recorded["region_share"])
    # and random actions start where the skills start (the same reset seeds)
    _, _, random = evaluate_run_folder(tiny_runs / "fog-seed0", random_actions=True)
    starts = np.stack([t.states[0] for t in evaluation.trajectories])
    assert np.array_equal(starts, np.stack([t.states[0] for t in random.trajectories]))


def test_report_skills_writes_the_figure_and_names_runs_without_a_model(tiny_runs, tmp_path, capsys):
    runs = tmp_path / "runs"
    shutil.copytree(tiny_runs, runs)
    (runs / "metra-seed0" / "model.zip").unlink()
    assert main(["report", str(runs), "--skills"]) == 0
    markdown = (runs / "report.md").read_text()
    assert "## Skills" in markdown and "![skills](report_skills.png)" in markdown
    assert imread(runs / "report_skills.png").shape[0] == pytest.approx(3 * 3.6 * 80, abs=2)  # metra's row: a note


def test_without_any_model_there_is_no_figure_and_the_report_says_so(tiny_runs, tmp_path):
    runs = tmp_path / "runs"
    shutil.copytree(tiny_runs, runs)
    for model in runs.rglob("model.zip"):
        model.unlink()
    markdown, _, _ = write_report(runs, skills=True)
    assert "No run kept its model.zip" in markdown and not (runs / "report_skills.png").exists()


def test_skills_at_steps_is_refused(tiny_runs):
    with pytest.raises(ReportError, match="at_steps"):
        write_report(tiny_runs, skills=True, at_steps=400)
