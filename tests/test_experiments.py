"""The experiment command line: train -> eval -> report, resuming, sweeps (local pool, Ray) and config validation."""

import hashlib
import json
import shutil
import zipfile
from pathlib import Path

import pytest
import yaml
from conftest import KillAt, Killed

from sb3_fog import FoG
from sb3_fog.experiments import (
    ConfigError,
    ExportError,
    RunExistsError,
    expand_sweep,
    export_results,
    load_config,
    run_sweep,
    train,
)
from sb3_fog.experiments.checkpoints import latest_checkpoint
from sb3_fog.experiments.cli import main
from sb3_fog.registry import METHODS

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
TINY = CONFIGS / "tiny_point.yaml"  # 3 epochs of 8 x 50 steps, checkpoints every 400 steps
ALL_CONFIGS = sorted(CONFIGS.rglob("*.yaml"))


def test_train_eval_report_end_to_end(tmp_path, capsys):
    run = tmp_path / "runs" / "tiny"
    assert main(["train", str(TINY), "--out", str(run)]) == 0
    report = json.loads((run / "metrics.json").read_text())
    assert report["total_timesteps"] == report["budget_timesteps"] == 1200
    assert {"state_coverage", "region_share", "safe_state_coverage", "mean_score"} <= set(report["metrics"])
    assert report["config"]["name"] == "tiny_point" and report["seed"] == 0 and report["wall_clock_s"] > 0
    assert report["run"]["resumed_from"] is None and report["run"]["replay_buffer_size"] == 1200
    for name in ("model.zip", "skills.png", "config.yaml", "checkpoints/latest.json", "eval/evaluations.jsonl"):
        assert (run / name).is_file(), name
    assert list((run / "tb").glob("FoG_1/events.out.tfevents.*"))
    # the config SB3 was given is not changed by it (SB3 writes into policy_kwargs)
    assert report["config"]["algo_kwargs"]["policy_kwargs"] == {"net_arch": [32, 32]}

    # eval is sb3_fog.applications.saved_models's command line; the run's config fills in env, score, region and the
    # evaluation seed, so it reproduces the final evaluation exactly
    assert main(["eval", str(run / "model.zip"), "--video-skills", "0"]) == 0
    evaluated = json.loads((run / "evaluation" / "metrics.json").read_text())
    assert evaluated["settings"]["env"] == "sb3_fog/PointNav-v0" and evaluated["metrics"] == report["metrics"]

    assert main(["report", str(tmp_path / "runs"), "--out", str(tmp_path / "report.md")]) == 0
    text = (tmp_path / "report.md").read_text()
    assert "| tiny_point | `sb3_fog/PointNav-v0` | fog | default | - |" in text
    assert "Skipped 1 metrics.json" in text  # the eval's, which has no training config
    assert (tmp_path / "report.png").stat().st_size > 1000
    # the periodic evaluation (every 800 steps) as a learning curve
    assert "## During training" in text and "| tiny_point | fog | default |" in text
    assert "| 800 |" in text.split("## During training")[1]
    assert (tmp_path / "report_curves_tiny_point.png").stat().st_size > 1000

    # export keeps the three small files per run; the report on the copy is the same, curves included
    assert main(["export", str(tmp_path / "runs"), str(tmp_path / "kept")]) == 0
    assert "exported 1 finished runs" in capsys.readouterr().out
    kept = sorted(str(path.relative_to(tmp_path / "kept")) for path in (tmp_path / "kept").rglob("*") if path.is_file())
    assert kept == ["tiny/config.yaml", "tiny/eval/evaluations.jsonl", "tiny/metrics.json"]
    assert main(["report", str(tmp_path / "kept"), "--out", str(tmp_path / "kept.md")]) == 0

    def tables(markdown: str) -> list[str]:
        return [line for line in markdown.splitlines() if line.startswith("|")]

    assert tables((tmp_path / "kept.md").read_text()) == tables(text)


def _finished_run(run: Path, seed: int) -> None:
    """The three result files of a finished run, written by hand (no training)."""
    (run / "eval").mkdir(parents=True)
    (run / "config.yaml").write_text(TINY.read_text())
    (run / "metrics.json").write_text(json.dumps({"metrics": {"state_coverage": 3.0}, "config": {"name": "x"}, "seed": seed}))
    (run / "eval" / "evaluations.jsonl").write_text('{"timesteps": 800, "state_coverage": 2.0}\n')


def test_export_copies_finished_runs_only_and_never_replaces_kept_results_silently(tmp_path, capsys):
    runs, kept = tmp_path / "runs", tmp_path / "kept"
    _finished_run(runs / "a-seed0", 0)
    _finished_run(runs / "a-seed1", 1)
    (runs / "a-seed1" / "eval" / "evaluations.jsonl").unlink()  # a run without periodic evaluations
    (runs / "a-seed1" / "model.zip").write_bytes(b"big")  # models and checkpoints stay behind
    (runs / "unfinished" / "checkpoints").mkdir(parents=True)
    exported = export_results(runs, kept)
    assert [str(run.run) for run in exported] == ["a-seed0", "a-seed1"]
    assert exported[1].missing == ["eval/evaluations.jsonl"] and len(exported[0].copied) == 3
    assert not (kept / "unfinished").exists() and not (kept / "a-seed1" / "model.zip").exists()
    assert [len(run.unchanged) for run in export_results(runs, kept)] == [3, 2]  # again: nothing to copy

    (kept / "a-seed0" / "metrics.json").write_text("{}")  # kept results that differ from the run's
    (runs / "a-seed1" / "config.yaml").write_text("name: changed\n")
    with pytest.raises(ExportError, match="2 destination files differ") as error:
        export_results(runs, kept)
    assert "a-seed0/metrics.json" in str(error.value) and "a-seed1/config.yaml" in str(error.value)
    assert (kept / "a-seed0" / "metrics.json").read_text() == "{}"  # checked first: nothing was copied
    assert (kept / "a-seed1" / "config.yaml").read_text() == TINY.read_text()
    assert main(["export", str(runs), str(kept), "--overwrite"]) == 0
    assert "a-seed1: copied 1, unchanged 1, the run has no eval/evaluations.jsonl" in capsys.readouterr().out
    assert (kept / "a-seed0" / "metrics.json").read_bytes() == (runs / "a-seed0" / "metrics.json").read_bytes()

    # with the model: model.zip (and skills.png where the run has one) too, for a model to commit
    with_model = tmp_path / "with_model"
    assert main(["export", str(runs / "a-seed1"), str(with_model), "--with-model"]) == 0
    assert (with_model / "model.zip").read_bytes() == b"big" and (with_model / "config.yaml").is_file()
    assert "the run has no eval/evaluations.jsonl, skills.png" in capsys.readouterr().out

    with pytest.raises(SystemExit) as exit_info:  # copies inside the runs folder would be read as runs
        main(["export", str(runs), str(runs / "kept")])
    assert exit_info.value.code == 2 and "is inside the runs folder" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["export", str(tmp_path / "empty"), str(kept)])
    assert "no finished run under" in capsys.readouterr().err


def test_killed_run_resumes_from_its_checkpoint_to_the_uninterrupted_total(tmp_path):
    # 1,000 steps is not a whole number of 400-step epochs: SB3 finishes the epoch it began (1,200)
    budget = ["total_timesteps=1000", "epochs=null"]
    full = train(load_config(TINY, overrides=[*budget, "eval.every=0"]), tmp_path / "full").report
    config = load_config(TINY, overrides=[*budget, "eval.every=250"])
    killed = tmp_path / "killed"
    with pytest.raises(Killed):  # evaluated at 250 and 500, checkpointed at 400, killed at 550
        train(config, killed, callbacks=[KillAt(550)])  # in the middle of the epoch after the first checkpoint
    assert latest_checkpoint(killed / "checkpoints").timesteps == 400 and not (killed / "metrics.json").exists()
    with pytest.raises(RunExistsError, match="--resume"):
        train(config, killed)

    resumed = train(config, killed, resume=True).report
    assert resumed["total_timesteps"] == full["total_timesteps"] == 1200
    assert resumed["run"]["resumed_from"] == 400
    # the replay buffer came back with the model: it holds every transition, as the uninterrupted run's
    assert resumed["run"]["replay_buffer_size"] == full["run"]["replay_buffer_size"] == 1200
    # and the schedule is the same: epochs of collection then 5 gradient steps, none lost or added
    n_updates = [FoG.load(path / "model.zip", device="cpu")._n_updates for path in (tmp_path / "full", killed)]
    assert n_updates == [15, 15]
    # the killed session's evaluation after the checkpoint (500) is forgotten, and the resumed one keeps
    # the schedule of step 0 (multiples of 250, not 400 + 250 k), the last periodic one included: one curve
    lines = (killed / "eval" / "evaluations.jsonl").read_text().splitlines()
    assert [json.loads(line)["timesteps"] for line in lines] == [250, 500, 750, 1000]


def test_cli_resume_with_the_full_budget_after_a_smaller_one(tmp_path, capsys):
    run = str(tmp_path / "run")
    assert main(["train", str(TINY), "--out", run, "--set", "epochs=1", "--set", "eval.every=0"]) == 0
    assert json.loads(Path(run, "metrics.json").read_text())["total_timesteps"] == 400
    with pytest.raises(SystemExit) as exit_info:  # a finished run is not overwritten
        main(["train", str(TINY), "--out", run, "--set", "eval.every=0"])
    assert exit_info.value.code == 2 and "--resume" in capsys.readouterr().err

    assert main(["train", str(TINY), "--out", run, "--set", "eval.every=0", "--resume"]) == 0
    report = json.loads(Path(run, "metrics.json").read_text())
    assert report["total_timesteps"] == 1200 and report["run"]["resumed_from"] == 400
    with pytest.raises(SystemExit) as exit_info:  # resuming with another config is refused
        main(["train", str(TINY), "--out", run, "--resume", "--set", "algo_kwargs.gradient_steps=6"])
    assert exit_info.value.code == 2 and "config key 'algo_kwargs'" in capsys.readouterr().err


def _tiny_sweep(tmp_path: Path) -> Path:
    path = tmp_path / "sweep.yaml"
    sweep = {
        "name": "tiny",
        "base": str(TINY),
        "methods": ["fog", "metra"],
        "seeds": [0, 1],
        "overrides": {"epochs": 1, "eval.every": 0, "checkpoint_every": 0, "eval.n_skills": 4},
    }
    path.write_text(yaml.safe_dump(sweep))
    return path


RUN_NAMES = ["default-fog-seed0", "default-fog-seed1", "default-metra-seed0", "default-metra-seed1"]


def _check_sweep_resumes(sweep: Path, out: Path, executor: str) -> None:
    first = run_sweep(expand_sweep(sweep), out, executor=executor, workers=2, log=lambda line: None)
    assert [outcome.status for outcome in first] == ["trained"] * 4
    assert sorted(path.name for path in out.iterdir()) == RUN_NAMES
    for name in RUN_NAMES:
        report = json.loads((out / name / "metrics.json").read_text())
        assert f"{report['config']['setting']}-{report['config']['method']}-seed{report['seed']}" == name
    stamps = {name: (out / name / "metrics.json").stat().st_mtime_ns for name in RUN_NAMES}

    shutil.rmtree(out / "default-metra-seed1")  # as if that run had been lost
    second = run_sweep(expand_sweep(sweep), out, executor=executor, workers=2, log=lambda line: None)
    assert {outcome.name: outcome.status for outcome in second} == {
        "default-fog-seed0": "skipped",
        "default-fog-seed1": "skipped",
        "default-metra-seed0": "skipped",
        "default-metra-seed1": "trained",
    }
    for name in RUN_NAMES[:3]:
        assert (out / name / "metrics.json").stat().st_mtime_ns == stamps[name]
    assert (out / "default-metra-seed1" / "metrics.json").is_file()


def test_local_sweep_redoes_only_the_missing_run(tmp_path, capsys):
    sweep = _tiny_sweep(tmp_path)
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "dry"), "--dry-run"]) == 0
    assert capsys.readouterr().out.count("new") == 4
    _check_sweep_resumes(sweep, tmp_path / "out", "local")


def test_sweep_runs_a_chosen_part_of_its_grid_under_the_grid_names(tmp_path, capsys):
    sweep = _tiny_sweep(tmp_path)
    part = expand_sweep(sweep, seeds=[1, 2], methods=["metra"])
    assert [run.name for run in part] == ["default-metra-seed1", "default-metra-seed2"]
    assert [(run.config.method, run.config.seed) for run in part] == [("metra", 1), ("metra", 2)]
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "dry"), "--dry-run", "--seeds", "0", "--methods", "fog"]) == 0
    assert capsys.readouterr().out.split() == ["new", str(tmp_path / "dry" / "default-fog-seed0")]
    with pytest.raises(ConfigError, match=r"\['lsd'\] are not methods of sweep"):
        expand_sweep(sweep, methods=["fog", "lsd"])


def test_sweep_runs_chosen_settings_under_the_grid_names(tmp_path, capsys):
    path = tmp_path / "ablation.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "ablation",
                "base": str(TINY),
                "methods": ["fog"],
                "seeds": [0],
                "settings": {"default": {}, "alpha0.5": {"score.kwargs.alpha": 0.5}, "alpha0.8": {"score.kwargs.alpha": 0.8}},
            }
        )
    )
    part = expand_sweep(path, settings=["alpha0.8", "alpha0.5"])  # the file's order, not the argument's
    assert [run.name for run in part] == ["alpha0.5-fog-seed0", "alpha0.8-fog-seed0"]
    assert [run.config.score.kwargs["alpha"] for run in part] == [0.5, 0.8]
    assert main(["sweep", str(path), "--out", str(tmp_path / "dry"), "--dry-run", "--settings", "alpha0.5"]) == 0
    assert capsys.readouterr().out.split() == ["new", str(tmp_path / "dry" / "alpha0.5-fog-seed0")]
    with pytest.raises(ConfigError, match=r"\['alpha0.3'\] are not settings of sweep"):
        expand_sweep(path, settings=["alpha0.3", "default"])


def test_ray_sweep_redoes_only_the_missing_run(tmp_path):
    ray = pytest.importorskip("ray")
    # One local instance for both passes (run_sweep leaves an instance it did not start running):
    # the second pass reuses its worker processes instead of starting Ray and torch again.
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        _check_sweep_resumes(_tiny_sweep(tmp_path), tmp_path / "out", "ray")
    finally:
        ray.shutdown()


BAD_OVERRIDES = [
    (["seeed=1"], "seeed"),
    (["env.skil_dim=3"], "env.skil_dim"),
    (["algo_kwargs.learning_rat=0.001"], "algo_kwargs.learning_rat"),
    (["algo_kwargs.seed=3"], "algo_kwargs.seed"),
    (["algo_kwargs.gradient_steps=fifty"], "algo_kwargs.gradient_steps"),
    (["algo_kwargs.learning_rate=fast"], "algo_kwargs.learning_rate"),
    (["algo_kwargs.policy_kwargs={net_arch: [8], activation_fn: Relu}"], "algo_kwargs.policy_kwargs.activation_fn"),
    (["env.skill_dim=two"], "env.skill_dim"),
    (["seed=1.5"], "seed"),
    (["env.id=sb3_fog/Nowhere-v0"], "env.id"),
    (["env.kwargs.max_episode_steps=0"], "env.kwargs.max_episode_steps"),
    (["score.name=north_pole"], "score.name"),
    (["score.kwargs.alpah=0.1"], "score.kwargs.alpah"),
    (["score.kwargs.alpha=1.5"], "score.kwargs.alpha"),
    (["score={name: clip, kwargs: {intentions: [only one text]}}"], "score.kwargs.intentions"),
    (["score={name: clip, kwargs: {intentions: [[a, b]], mode: fuzzy}}"], "score.kwargs.mode"),
    (["score={name: pixel_cheetah_left_floor, kwargs: {mode: graded}}"], "score.kwargs.mode"),
    (["score={name: pixel_cheetah_right_floor, kwargs: {mode: softmax, temperature: -1}}"], "score.kwargs.temperature"),
    (["score={name: noisy, kwargs: {flip_probability: 0.1, score: {name: nope}}}"], "score.kwargs.score.name"),
    (["score={name: noisy, kwargs: {score: {name: point_north}}}"], "score.kwargs.flip_probability"),
    (["score={name: llm_file, kwargs: {path: no/such/file.py}}"], "score.kwargs.path"),
    (["method=no_such_method"], "method"),
    (["policy=CnnPolicy"], "policy"),
    (["method=fr_sac"], "algo_kwargs.phi_net_arch"),  # FR-SAC (SAC) takes no phi
    (["env.n_envs=2"], "algo_kwargs.train_freq"),  # the tiny config counts train_freq in episodes
    (["total_timesteps=1000"], "total_timesteps"),  # and epochs: two budgets
    (["epochs=null"], "epochs"),  # no budget
    (["eval.region=up"], "eval.region"),
    (["env.state_normalization=running"], "env.state_normalization"),
    (["env.state_normalization=preset"], "env.state_normalization"),  # no preset statistics for the point env
    (["setting=a/b"], "setting"),
    (["seed.value=1"], "seed.value"),
    (["env=null"], "env"),
    (["eval=null"], "eval"),
    (["seed=-1"], "seed"),
    (["eval.seed=-1"], "eval.seed"),
    (["algo_kwargs.batch_size=-32"], "algo_kwargs.batch_size"),
    (["algo_kwargs.buffer_size=0"], "algo_kwargs.buffer_size"),
    (["algo_kwargs.gamma=1.5"], "algo_kwargs.gamma"),
    (["algo_kwargs.ent_coef=automatic"], "algo_kwargs.ent_coef"),
    (["algo_kwargs.phi_net_arch=[32, 0]"], "algo_kwargs.phi_net_arch"),
    (["algo_kwargs.policy_kwargs={net_arch: [32, 32], net_arc: [8]}"], "algo_kwargs.policy_kwargs.net_arc"),
    (["algo_kwargs.policy_kwargs={net_arch: [-32]}"], "algo_kwargs.policy_kwargs.net_arch"),
    (["algo_kwargs.policy_kwargs={n_critics: two}"], "algo_kwargs.policy_kwargs.n_critics"),
    (["env.kwargs={start_nois: 0.1}"], "env.kwargs.start_nois"),
    (["env.kwargs={max_step: fast}"], "env.kwargs.max_step"),
    (["algo_kwargs.train_freq=[8, episodes]"], "algo_kwargs.train_freq"),
    (["algo_kwargs.train_freq=0"], "algo_kwargs.train_freq"),
    (["algo_kwargs.train_freq=[8, step, 1]"], "algo_kwargs.train_freq"),
]


@pytest.mark.parametrize(("overrides", "key"), BAD_OVERRIDES, ids=[key for _, key in BAD_OVERRIDES])
def test_bad_config_fails_before_training_naming_the_key(overrides, key):
    with pytest.raises(ConfigError) as error:
        load_config(TINY, overrides=overrides)
    assert error.value.key == key and f"config key '{key}'" in str(error.value)


def test_bad_config_file_fails_on_the_command_line_before_training(tmp_path, capsys):
    data = yaml.safe_load(TINY.read_text())
    data["algo_kwargs"]["learning_rat"] = data["algo_kwargs"].pop("learning_starts")
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    with pytest.raises(SystemExit) as exit_info:
        main(["train", str(bad), "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "config key 'algo_kwargs.learning_rat' is unknown" in err and "learning_rate" in err
    assert not (tmp_path / "run").exists()  # nothing was built or written
    with pytest.raises(ConfigError, match="config key 'profiles.gpu'"):
        load_config(TINY, profile="gpu")


@pytest.mark.parametrize("key", ["env", "eval", "algo_kwargs", "env.kwargs"])
def test_validate_names_a_null_section_and_train_writes_nothing(key, tmp_path, capsys):
    data = yaml.safe_load(TINY.read_text())
    parent, _, child = key.rpartition(".")
    (data[parent] if parent else data)[child] = None
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    for command in (["validate", str(bad)], ["train", str(bad), "--out", str(tmp_path / "run")]):
        with pytest.raises(SystemExit) as exit_info:
            main(command)
        err = capsys.readouterr().err
        assert exit_info.value.code == 2 and f"config key '{key}' must be a mapping" in err and "Traceback" not in err
    assert not (tmp_path / "run").exists()


def test_every_config_and_sweep_validates(capsys, tmp_path, monkeypatch):
    """Every YAML under configs/, with each profile (CLIP configs validate without loading CLIP)."""
    from sb3_fog.dodont import InstructionNetwork, save_instruction_network

    assert len(ALL_CONFIGS) >= 20
    # the DoDont sweep names instruction networks the user trains first (relative to the working
    # directory): validation checks that they exist, so give it a working directory with two
    monkeypatch.chdir(tmp_path)
    for name in ("instruction.pt", "instruction_plus.pt"):
        save_instruction_network(InstructionNetwork((64, 64), hidden=8), tmp_path / "runs" / "dodont" / name)
    assert main(["validate", *map(str, ALL_CONFIGS)]) == 0
    out = capsys.readouterr().out
    # each file with its cpu and paper profiles, once for a file without profiles (tiny, the point learning checks)
    without_profiles = [config for config in ALL_CONFIGS if "\nprofiles:" not in config.read_text()]
    assert out.count("ok ") >= 2 * len(ALL_CONFIGS) - len(without_profiles)
    (tmp_path / "runs" / "dodont" / "instruction.pt").unlink()
    with pytest.raises(SystemExit):
        main(["validate", str(CONFIGS / "sweeps" / "halfcheetah_dodont.yaml")])
    assert "names no file: runs/dodont/instruction.pt" in capsys.readouterr().err


TINY_SAC_KWARGS = (
    "algo_kwargs={learning_starts: 200, batch_size: 32, gradient_steps: 5, buffer_size: 5000, "
    "policy_kwargs: {net_arch: [32, 32]}, device: cpu}"
)


@pytest.mark.parametrize(
    ("method", "overrides"),
    [
        ("metra", ["score=null"]),
        ("metra_plus", []),  # the point env's hand-written "north" reward as METRA+'s positive reward
        ("lsd", ["score=null"]),
        ("fr_sac", [TINY_SAC_KWARGS]),
    ],
)
def test_every_baseline_trains_saves_and_evaluates_through_the_configs(method, overrides, tmp_path):
    run = tmp_path / method
    arguments = ["train", str(TINY), "--out", str(run), "--set", f"method={method}", "--set", "epochs=2"]
    for override in overrides:
        arguments += ["--set", override]
    assert main(arguments) == 0
    report = json.loads((run / "metrics.json").read_text())
    assert report["config"]["method"] == method and report["total_timesteps"] == 800
    assert report["run"]["score_files"] == {}  # no score file, or no score at all (METRA, LSD)
    model = METHODS[method].algorithm.load(run / "model.zip", device="cpu")
    assert type(model) is METHODS[method].algorithm
    if method == "metra_plus":  # phi on the re-weighted objective, as FoG's (issue 34)
        assert model.weighted_phi_objective
    assert main(["eval", str(run / "model.zip"), "--video-skills", "0"]) == 0


def test_a_seed_reproduces_its_run_bit_for_bit_on_one_machine(tmp_path):
    # 8 trajectories stepped in 8 envs, as the HalfCheetah baselines are: the same seed must give the
    # same weights and metrics (what resuming or rerunning a seed relies on), another seed other weights.
    def weights_and_metrics(seed: int, name: str) -> tuple[bytes, dict]:
        run = tmp_path / name
        overrides = ["--set", f"seed={seed}", "--set", "env.n_envs=8", "--set", "algo_kwargs.train_freq=[50, step]"]
        assert main(["train", str(TINY), "--out", str(run), "--set", "epochs=2", *overrides]) == 0
        with zipfile.ZipFile(run / "model.zip") as archive:
            return archive.read("policy.pth"), json.loads((run / "metrics.json").read_text())["metrics"]

    first, again, other = weights_and_metrics(0, "a"), weights_and_metrics(0, "b"), weights_and_metrics(1, "c")
    assert first == again
    assert first[0] != other[0]


def test_metrics_record_the_hash_of_each_file_the_score_names(tmp_path):
    # The config holds a path; metrics.json must also say which file was behind it, nested scores included.
    score_file = tmp_path / "north.py"
    score_file.write_text("def score(state):\n    return 1.0 if state[1] > 0 else 0.5\n")
    digest = hashlib.sha256(score_file.read_bytes()).hexdigest()
    nested = (
        f"score={{name: noisy, kwargs: {{flip_probability: 0.1, score: {{name: llm_file, kwargs: {{path: {score_file}}}}}}}}}"
    )
    run = tmp_path / "run"
    assert main(["train", str(TINY), "--out", str(run), "--set", "epochs=1", "--set", nested]) == 0
    recorded = json.loads((run / "metrics.json").read_text())["run"]["score_files"]
    assert recorded == {"score.kwargs.score.kwargs.path": {"path": str(score_file), "sha256": digest}}

    plain_run = tmp_path / "plain"
    assert main(["train", str(TINY), "--out", str(plain_run), "--set", "epochs=1"]) == 0
    assert json.loads((plain_run / "metrics.json").read_text())["run"]["score_files"] == {}


def test_methods_that_need_a_score_say_so():
    for method in (
        "fog",
        "metra_plus",
        "guided_lsd",
        "guided_diayn",
        "guided_dads",
        "guided_csf",
        "fr_sac",
        "dodont",
        "dodont_plus",
    ):
        with pytest.raises(ConfigError, match="is missing") as error:
            load_config(TINY, overrides=[f"method={method}", "score=null"])
        assert error.value.key == "score"
