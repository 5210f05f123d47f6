"""The report's headline summary: final and last-three-evaluation means, bootstrap intervals over seeds."""

import json
from pathlib import Path

import numpy as np
import pytest

from sb3_fog.experiments.report import bootstrap_interval, last_evaluations_mean, write_report

CONFIG = {"name": "hc", "env": {"id": "sb3_fog/HalfCheetah-v0"}, "method": "fog", "setting": "default"}


def write_run(folder: Path, seed: int, final_flips: float, periodic_flips: list[float], north: float | None = None) -> None:
    """The result files of a finished run, by hand: metrics.json and eval/evaluations.jsonl."""
    (folder / "eval").mkdir(parents=True)
    metrics = {"flip_percentage": final_flips, "state_coverage": 40.0}
    if north is not None:
        metrics["region_state_share"] = north
    (folder / "metrics.json").write_text(json.dumps({"metrics": metrics, "config": CONFIG, "seed": seed, "total_timesteps": 1}))
    rows = [{"timesteps": 1000 * (i + 1), "flip_percentage": value, "state_coverage": 40.0} for i, value in enumerate(periodic_flips)]
    # written out of order: the summary sorts by env steps
    (folder / "eval" / "evaluations.jsonl").write_text("".join(json.dumps(row) + "\n" for row in reversed(rows)))


def test_last_three_mean_ignores_earlier_evaluations_and_needs_three():
    rows = [{"timesteps": t, "flip_percentage": v} for t, v in [(4, 0.0), (1, 90.0), (3, 6.0), (2, 3.0)]]
    assert last_evaluations_mean(rows, "flip_percentage") == pytest.approx(3.0)  # steps 2, 3, 4
    assert last_evaluations_mean(rows[:2], "flip_percentage") is None
    assert last_evaluations_mean(rows, "region_share") is None
    # shares are reported in %
    assert last_evaluations_mean([{"timesteps": i, "region_share": 0.5} for i in range(3)], "region_share") == 50.0


def test_bootstrap_interval_brackets_the_mean_and_narrows_with_more_seeds():
    rng = np.random.default_rng(0)
    few, many = rng.normal(10, 3, 4), rng.normal(10, 3, 64)
    low, high = bootstrap_interval(few)
    assert low < few.mean() < high and few.min() <= low and high <= few.max()
    low_many, high_many = bootstrap_interval(many)
    assert high_many - low_many < high - low
    assert bootstrap_interval([2.0]) is None and bootstrap_interval([]) is None
    assert bootstrap_interval([5.0, 5.0, 5.0]) == (5.0, 5.0)
    assert bootstrap_interval(few) == bootstrap_interval(few)  # seeded: the same numbers every time


def test_report_gives_final_and_last_three_per_seed_and_over_seeds(tmp_path):
    # seed 0 ends on a lucky evaluation (0% flips) after 40% and 50%: its last-three mean is 30%
    write_run(tmp_path / "s0", 0, 0.0, [90.0, 40.0, 50.0, 0.0])
    write_run(tmp_path / "s1", 1, 10.0, [0.0, 10.0, 10.0, 10.0])
    write_run(tmp_path / "s2", 2, 20.0, [20.0, 20.0, 20.0, 20.0])
    markdown, path, _ = write_report(tmp_path, out=tmp_path / "out" / "report.md")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    flips = next(entry for entry in summary if entry["metric"] == "flip_percentage")
    assert flips["final"] == {"0": 0.0, "1": 10.0, "2": 20.0} and flips["final_mean"] == pytest.approx(10.0)
    assert flips["last_three"] == {"0": pytest.approx(30.0), "1": pytest.approx(10.0), "2": pytest.approx(20.0)}
    assert flips["last_three_mean"] == pytest.approx(20.0)
    assert flips["last_three_std"] == pytest.approx(np.std([30.0, 10.0, 20.0]))
    low, high = flips["last_three_ci95"]
    assert 10.0 <= low < 20.0 < high <= 30.0
    assert "## Headline metrics, robust to one evaluation" in markdown
    assert "| hc | fog | default |" in markdown and "| 30, 10, 20 |" in markdown
    assert {entry["metric"] for entry in summary} == {"flip_percentage", "state_coverage"}


def test_report_says_when_a_run_has_too_few_evaluations(tmp_path):
    write_run(tmp_path / "s0", 0, 5.0, [5.0, 5.0, 5.0])
    write_run(tmp_path / "s1", 1, 7.0, [7.0])
    markdown, _, _ = write_report(tmp_path)
    flips = next(e for e in json.loads((tmp_path / "summary.json").read_text()) if e["metric"] == "flip_percentage")
    assert flips["last_three"]["1"] is None and flips["last_three_mean"] is None and flips["final_mean"] == 6.0
    assert "(a run has < 3 evaluations)" in markdown


def write_setting_run(folder: Path, method: str, setting: str, seed: int, flips: list[float]) -> None:
    (folder / "eval").mkdir(parents=True)
    config = {**CONFIG, "method": method, "setting": setting}
    report = {"metrics": {"flip_percentage": flips[-1], "state_coverage": 40.0}, "config": config, "seed": seed, "total_timesteps": 1}
    (folder / "metrics.json").write_text(json.dumps(report))
    rows = [{"timesteps": 1000 * (i + 1), "flip_percentage": v, "state_coverage": 40.0} for i, v in enumerate(flips)]
    (folder / "eval" / "evaluations.jsonl").write_text("".join(json.dumps(row) + "\n" for row in rows))


@pytest.fixture
def sweep_like(tmp_path):
    """FoG, METRA and LSD at their defaults, FoG's alpha ablation and two named FoG variants, 2 seeds each."""
    cells = [("fog", "default"), ("metra", "default"), ("lsd", "default"), ("fog", "alpha0.5"), ("fog", "alpha0.8"),
             ("fog", "paper_score_only"), ("fog", "phi_weighting_only")]
    for method, setting in cells:
        for seed in (0, 1):
            write_setting_run(tmp_path / f"{setting}-{method}-seed{seed}", method, setting, seed, [10.0, 20.0, 30.0])
    return tmp_path


def test_report_draws_one_curves_figure_per_comparison(sweep_like):
    from sb3_fog.experiments.report import collect_reports, default_comparisons, group_reports

    groups = group_reports(collect_reports(sweep_like)[0])
    drawn = {c.title: sorted(groups[n].label for n in c.members) for c in default_comparisons(groups)}
    assert drawn == {
        "hc: FoG vs METRA": ["fog", "metra"],
        "hc: methods": ["fog", "lsd", "metra"],
        "hc: fog alpha ablation": ["fog", "fog/alpha0.5", "fog/alpha0.8"],
        "hc: fog variants": ["fog", "fog/paper_score_only", "fog/phi_weighting_only"],
    }
    markdown, path, _ = write_report(sweep_like)
    figures = sorted(p.name for p in sweep_like.glob("report_curves_*.png"))
    assert figures == ["report_curves_hc_fog_alpha_ablation.png", "report_curves_hc_fog_variants.png",
                       "report_curves_hc_fog_vs_metra.png", "report_curves_hc_methods.png"]
    assert all(f"]({name})" in markdown for name in figures)
    assert not (sweep_like / "report_curves.png").exists()


def test_report_compare_picks_the_named_runs_and_refuses_unknown_labels(sweep_like):
    from sb3_fog.experiments.config import ConfigError

    markdown, _, _ = write_report(sweep_like, compare=["Alpha only=fog/alpha0.5,fog/alpha0.8"])
    assert [p.name for p in sweep_like.glob("report_curves_*.png")] == ["report_curves_alpha_only.png"]
    assert "### Alpha only" in markdown
    with pytest.raises(ConfigError, match="no runs labelled 'fog/alpha9'.*hc:fog/alpha0.5"):
        write_report(sweep_like, compare=["x=fog,fog/alpha9"])
    with pytest.raises(ConfigError, match="write TITLE=label"):
        write_report(sweep_like, compare=["no equals sign"])


def test_a_lone_group_still_gets_its_curves(tmp_path):
    write_run(tmp_path / "s0", 0, 5.0, [5.0, 5.0, 5.0])
    markdown, _, _ = write_report(tmp_path)
    assert [p.name for p in tmp_path.glob("report_curves_*.png")] == ["report_curves_hc.png"]


def write_budget_run(folder: Path, seed: int, epochs: int, periodic_flips: list[float], final_flips: float) -> None:
    """A run of ``epochs`` epochs whose config says so (the budget enters the config hash)."""
    write_run(folder, seed, final_flips, periodic_flips)
    report = json.loads((folder / "metrics.json").read_text())
    report["config"] = {**CONFIG, "epochs": epochs, "total_timesteps": None}
    report["total_timesteps"] = 1000 * len(periodic_flips)
    report["wall_clock_s"] = 60.0 * epochs
    (folder / "metrics.json").write_text(json.dumps(report))


def test_at_steps_cuts_longer_runs_and_pools_them_with_shorter_ones(tmp_path):
    # seed 0 trained 4 evaluations long, seed 1 only 2: at 2,000 steps they are one group
    write_budget_run(tmp_path / "long" / "s0", 0, epochs=20, periodic_flips=[10.0, 30.0, 99.0, 99.0], final_flips=99.0)
    write_budget_run(tmp_path / "short" / "s1", 1, epochs=10, periodic_flips=[50.0, 70.0], final_flips=0.0)
    write_budget_run(tmp_path / "short" / "s2", 2, epochs=10, periodic_flips=[50.0], final_flips=0.0)  # never evaluated at 2,000
    markdown, _, _ = write_report([tmp_path / "long", tmp_path / "short"], out=tmp_path / "r" / "report.md", at_steps=2000)
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    flips = [entry for entry in summary if entry["metric"] == "flip_percentage"]
    assert len(flips) == 1  # the budget no longer splits the runs
    # the evaluation at 2,000 steps stands for the final one; the long run's later 99s are not read
    assert flips[0]["final"] == {"0": 30.0, "1": 70.0}
    assert flips[0]["last_three"] == {"0": None, "1": None}  # two evaluations up to 2,000 steps
    assert "at 2,000 env steps" in markdown and "s2" in markdown.split("Left out")[1]
    assert "| 2,000 | - |" in markdown  # env steps as cut, no wall-clock
    # without at_steps the budgets stay apart and the long run's final evaluation counts
    write_report([tmp_path / "long", tmp_path / "short"], out=tmp_path / "all" / "report.md")
    summary = json.loads((tmp_path / "all" / "summary.json").read_text())
    finals = [entry["final"] for entry in summary if entry["metric"] == "flip_percentage"]
    assert {"0": 99.0} in finals and len(finals) == 2


def test_at_steps_and_several_folders_refuse_bad_input(tmp_path):
    write_budget_run(tmp_path / "a" / "s0", 0, epochs=10, periodic_flips=[10.0, 20.0], final_flips=20.0)
    with pytest.raises(ValueError, match="positive"):
        write_report(tmp_path, at_steps=0)
    with pytest.raises(FileNotFoundError, match="1,500 env steps"):
        write_report(tmp_path, at_steps=1500)
    with pytest.raises(ValueError, match="--out"):
        write_report([tmp_path / "a", tmp_path / "a"])
    # the same run reached through two folders (or a rerun of one seed beside it) is refused, not averaged in twice
    with pytest.raises(ValueError, match="seed 0"):
        write_report([tmp_path / "a", tmp_path / "a"], out=tmp_path / "r.md")


def test_report_cli_takes_several_folders_and_at_steps(tmp_path, capsys):
    from sb3_fog.experiments.cli import main

    write_budget_run(tmp_path / "a" / "s0", 0, epochs=20, periodic_flips=[10.0, 30.0, 99.0], final_flips=99.0)
    write_budget_run(tmp_path / "b" / "s1", 1, epochs=10, periodic_flips=[50.0, 70.0], final_flips=70.0)
    assert main(["report", str(tmp_path / "a"), str(tmp_path / "b"), "--at-steps", "2000", "--out", str(tmp_path / "r.md")]) == 0
    assert "| 0, 1 |" in (tmp_path / "r.md").read_text()  # the two budgets pooled at 2,000 steps
    with pytest.raises(SystemExit) as exit_info:  # several folders, no --out: one line, exit 2
        main(["report", str(tmp_path / "a"), str(tmp_path / "b")])
    assert exit_info.value.code == 2 and "--out" in capsys.readouterr().err
