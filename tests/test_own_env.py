"""The experiment CLI on an env sb3_fog does not ship (``own/Walker-v0`` of tests/own_env_package.py):
a config names the module that registers it, its state layout and its statistics (given or computed),
and train, resume, eval, gallery and sweep run on it; a bad layout or statistics fails in one line."""

import json
from pathlib import Path

import pytest
import yaml

from sb3_fog.applications.saved_models import load_model
from sb3_fog.envs import ENV_RECORDS, LAYOUTS, EnvRecord, StateLayout
from sb3_fog.envs.statistics import STATE_STATISTICS, StateStatistics, preset_statistics
from sb3_fog.experiments import ConfigError, expand_sweep, load_config, run_sweep
from sb3_fog.experiments import env_section as env_section_module
from sb3_fog.experiments.cli import main

#: 2 epochs of 4 trajectories x 25 steps = 200 env steps, checkpoints every 100.
OWN_CONFIG = {
    "name": "own_walker",
    "method": "fog",
    "env": {
        "module": "own_env_package",
        "id": "own/Walker-v0",
        "layout": {"position_dims": [0, 1]},
        "state_normalization": {"computed": {"n_rollouts": 20, "rollout_length": 25}},
    },
    "score": {"name": "point_north", "kwargs": {"alpha": 0.0}},  # y = obs[1] > 0, as on the point env
    "algo_kwargs": {
        "learning_starts": 100,
        "batch_size": 16,
        "gradient_steps": 2,
        "buffer_size": 1000,
        "train_freq": [4, "episode"],
        "policy_kwargs": {"net_arch": [16, 16]},
        "phi_net_arch": [16, 16],
        "device": "cpu",
    },
    "epochs": 2,
    "trajectories_per_epoch": 4,
    "checkpoint_every": 100,
    "eval": {"every": 100, "n_skills": 4, "region": "north"},
    "progress_bar": False,
}


@pytest.fixture(autouse=True)
def _own_layouts_forgotten():
    """Each test starts without the records that configs registered (sb3_fog's own stay)."""
    before = dict(ENV_RECORDS)
    yield
    ENV_RECORDS.clear()
    ENV_RECORDS.update(before)
    env_section_module._CONFIG_LAYOUTS.clear()


def own_config(tmp_path: Path, env: dict | None = None, name: str = "own.yaml") -> Path:
    """The own env's config as a file, with ``env`` keys replaced."""
    data = yaml.safe_load(yaml.safe_dump(OWN_CONFIG))
    data["env"].update(env or {})
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_train_resume_eval_and_gallery_on_an_own_env_with_computed_statistics(tmp_path, monkeypatch, capsys):
    config, run = own_config(tmp_path), tmp_path / "run"
    assert main(["train", str(config), "--out", str(run), "--set", "epochs=1"]) == 0
    recorded = yaml.safe_load((run / "config.yaml").read_text())["env"]
    statistics = recorded["state_normalization"]
    assert set(statistics) == {"mean", "std"} and len(statistics["mean"]) == 4 and min(statistics["std"]) > 0
    assert recorded["module"] == "own_env_package" and recorded["layout"] == {"position_dims": [0, 1]}
    assert LAYOUTS["own/Walker-v0"] == StateLayout(position_dims=(0, 1))  # found by id, as sb3_fog's envs' are
    model = load_model(run / "model.zip")
    assert model.state_normalization.mean == tuple(statistics["mean"])  # what the policy saw is what was recorded

    # --resume takes the recorded statistics: no new rollouts, and the config matches the run's
    def no_rollouts(*args, **kwargs):
        raise AssertionError("a resumed run recomputed its statistics")

    monkeypatch.setattr(env_section_module, "compute_state_statistics", no_rollouts)
    assert main(["train", str(config), "--out", str(run), "--resume"]) == 0
    report = json.loads((run / "metrics.json").read_text())
    assert report["total_timesteps"] == 200 and report["run"]["resumed_from"] == 100
    assert report["config"]["env"]["state_normalization"] == statistics
    assert {"state_coverage", "region_share", "safe_state_coverage", "mean_score"} <= set(report["metrics"])
    assert [json.loads(line)["timesteps"] for line in (run / "eval" / "evaluations.jsonl").read_text().splitlines()] == [
        100,
        200,
    ]

    ENV_RECORDS.pop("own/Walker-v0", None)  # as in a new process: eval and gallery read the layout from the run
    env_section_module._CONFIG_LAYOUTS.clear()
    assert main(["eval", str(run / "model.zip"), "--video-skills", "0"]) == 0
    evaluated = json.loads((run / "evaluation" / "metrics.json").read_text())
    assert evaluated["settings"]["env"] == "own/Walker-v0" and evaluated["settings"]["region"] == "north"
    assert evaluated["metrics"] == report["metrics"]  # the run's final evaluation, reproduced

    assert main(["gallery", str(run / "model.zip"), "--out", str(tmp_path / "gallery"), "--skills", "2"]) == 0
    assert "own/Walker-v0" in (tmp_path / "gallery" / "index.html").read_text()
    assert "RenderingUnavailable" in capsys.readouterr().err  # the walker draws no frames: trajectories only


def test_a_sweep_runs_an_env_named_in_gymnasiums_module_form_with_given_statistics(tmp_path):
    statistics = {"mean": [0.0, 0.0, 0.0, 0.0], "std": [2.0, 2.0, 0.5, 0.5]}
    base = own_config(
        tmp_path,
        {
            "module": None,
            "id": "own_env_package:own/Walker-v0",
            "state_normalization": statistics,
            "kwargs": {"max_episode_steps": 20},
        },
    )
    sweep = tmp_path / "sweep.yaml"
    overrides = {"epochs": 1, "eval.every": 0, "checkpoint_every": 0}
    sweep.write_text(
        yaml.safe_dump({"name": "own", "base": str(base), "methods": ["fog"], "seeds": [0], "overrides": overrides})
    )
    # the run trains in a spawned worker process, which imports the module named in the id itself
    outcomes = run_sweep(expand_sweep(sweep), tmp_path / "out", workers=1, log=lambda line: None)
    assert [outcome.status for outcome in outcomes] == ["trained"]
    run = tmp_path / "out" / "default-fog-seed0"
    assert load_model(run / "model.zip").state_normalization.std == tuple(statistics["std"])
    assert main(["eval", str(run / "model.zip"), "--video-skills", "0", "--out", str(tmp_path / "eval")]) == 0
    evaluated = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert evaluated["settings"]["max_episode_steps"] == 20 and evaluated["metrics"]["mean_episode_length"] == 20
    assert evaluated["metrics"] == json.loads((run / "metrics.json").read_text())["metrics"]


def test_a_module_may_register_the_layout_and_preset_statistics_itself(tmp_path, monkeypatch):
    import own_env_package  # noqa: F401  (registers the id)

    statistics = StateStatistics((0.0,) * 4, (1.0,) * 4)
    monkeypatch.setitem(ENV_RECORDS, "own/Walker-v0", EnvRecord(StateLayout(position_dims=(0, 1)), statistics))
    assert LAYOUTS["own/Walker-v0"] == StateLayout(position_dims=(0, 1)) and STATE_STATISTICS["own/Walker-v0"] == statistics
    config = load_config(own_config(tmp_path, {"layout": None, "state_normalization": "preset"}))
    assert config.env.layout is None and config.env.state_normalization == "preset"
    with pytest.raises(ConfigError, match=r"config key 'env.layout' contradicts own/Walker-v0's own layout"):
        load_config(own_config(tmp_path, {"layout": {"position_dims": [1, 0]}}))


def test_a_record_with_statistics_only_takes_the_configs_layout_and_keeps_them(tmp_path, monkeypatch):
    import own_env_package  # noqa: F401  (registers the id)

    statistics = StateStatistics((0.0,) * 4, (2.0,) * 4)
    monkeypatch.setitem(ENV_RECORDS, "own/Walker-v0", EnvRecord(statistics=statistics))
    assert "own/Walker-v0" not in LAYOUTS and STATE_STATISTICS["own/Walker-v0"] == statistics
    with pytest.raises(ConfigError, match="config key 'env.id' names 'own/Walker-v0', which has no state layout"):
        load_config(own_config(tmp_path, {"layout": None, "state_normalization": "preset"}))
    config_file = own_config(tmp_path, {"state_normalization": "preset"})
    assert main(["train", str(config_file), "--out", str(tmp_path / "run"), "--set", "epochs=1"]) == 0
    assert ENV_RECORDS["own/Walker-v0"] == EnvRecord(StateLayout(position_dims=(0, 1)), statistics)
    assert preset_statistics("own/Walker-v0") == statistics


def test_the_views_of_the_records_refuse_writes_naming_the_table():
    with pytest.raises(TypeError, match=r"LAYOUTS is a read-only view of sb3_fog.envs.ENV_RECORDS: set ENV_RECORDS\['x'\]"):
        LAYOUTS["x"] = StateLayout(position_dims=(0,))
    with pytest.raises(TypeError, match="STATE_STATISTICS is a read-only view"):
        STATE_STATISTICS["x"] = StateStatistics((0.0,), (1.0,))
    assert "x" not in ENV_RECORDS and "sb3_fog/PointNav-v0" not in STATE_STATISTICS  # the point env has no preset
    with pytest.raises(KeyError, match="no preset state statistics for env id 'sb3_fog/PointNav-v0'"):
        preset_statistics("sb3_fog/PointNav-v0")


def test_a_run_folder_written_before_the_own_env_keys_still_resumes(tmp_path):
    tiny, run = Path(__file__).resolve().parents[1] / "configs" / "tiny_point.yaml", tmp_path / "run"
    overrides = ["--set", "eval.every=0", "--set", "checkpoint_every=400"]
    assert main(["train", str(tiny), "--out", str(run), "--set", "epochs=1", *overrides]) == 0
    saved = yaml.safe_load((run / "config.yaml").read_text())
    del saved["env"]["module"], saved["env"]["layout"]  # as an older sb3_fog wrote it
    (run / "config.yaml").write_text(yaml.safe_dump(saved, sort_keys=False))
    assert main(["train", str(tiny), "--out", str(run), "--resume", *overrides]) == 0
    assert json.loads((run / "metrics.json").read_text())["total_timesteps"] == 1200


def one_error_line(capsys, prog: str = "sb3-fog validate") -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err and len(lines) == 1 and lines[0].startswith(f"{prog}: error: "), err
    return lines[0]


BAD_ENVS = [
    ({"module": "no_such_package.envs"}, "env.module", "does not import: no_such_package.envs: ModuleNotFoundError"),
    ({"module": "own env"}, "env.module", "must name a Python module"),
    ({"module": None, "id": "own/Nowhere-v0"}, "env.id", "unregistered env 'own/Nowhere-v0'"),
    ({"module": None, "id": "no_such_package:own/Walker-v0"}, "env.id", "does not import: no_such_package"),
    (
        {"layout": None},
        "env.id",
        "names 'own/Walker-v0', which has no state layout for the evaluation metrics: give env.layout",
    ),
    (
        {"layout": {"position_dims": [0, 4]}},
        "env.layout.position_dims",
        "reads index 4, but own/Walker-v0's observation has 4 dims",
    ),
    ({"layout": {"position_dims": [0, 1], "pitch_dim": 7}}, "env.layout.pitch_dim", "reads index 7"),
    ({"layout": {"position_dims": [0, -1]}}, "env.layout.position_dims", "must be >= 0"),
    ({"layout": {"position_dims": [0, 1, 2]}}, "env.layout.position_dims", "must hold 1 or 2 indices"),
    ({"layout": {"position_dims": [1, 1]}}, "env.layout.position_dims", "names one index twice"),
    ({"layout": {"position_dim": [0, 1]}}, "env.layout.position_dim", "is unknown (did you mean 'position_dims'?)"),
    ({"layout": {"position_dims": "x"}}, "env.layout.position_dims", "must be a list, got str 'x'"),
    ({"layout": {}}, "env.layout.position_dims", "is missing"),
    (
        {"state_normalization": {"mean": [0.0] * 4, "std": [1.0] * 3}},
        "env.state_normalization.std",
        "has 3 values but mean has 4",
    ),
    (
        {"state_normalization": {"mean": [0.0] * 3, "std": [1.0] * 3}},
        "env.state_normalization.mean",
        "has 3 values, but own/Walker-v0's observation has 4",
    ),
    (
        {"state_normalization": {"mean": [0.0] * 4, "std": [1.0, -1.0, 1.0, 1.0]}},
        "env.state_normalization.std",
        "must be > 0 (it divides the state); index 1 is -1.0",
    ),
    (
        {"state_normalization": {"mean": [0.0, float("nan"), 0.0, 0.0], "std": [1.0] * 4}},
        "env.state_normalization.mean",
        "must be finite numbers; index 1 is nan",
    ),
    (
        {"state_normalization": {"mean": "zeros", "std": [1.0] * 4}},
        "env.state_normalization.mean",
        "must be a list of numbers",
    ),
    ({"state_normalization": {"mean": [0.0] * 4}}, "env.state_normalization", "as a mapping takes mean and std, or computed"),
    (
        {"state_normalization": "running"},
        "env.state_normalization",
        "must be preset, computed, {mean: [...], std: [...]} or null",
    ),
    ({"state_normalization": "preset"}, "env.state_normalization", "no preset statistics for 'own/Walker-v0'"),
    ({"state_normalization": {"computed": {"n_rollout": 5}}}, "env.state_normalization.computed.n_rollout", "is unknown"),
    (
        {"state_normalization": {"computed": 20}},
        "env.state_normalization.computed",
        "must be a mapping of n_rollouts, rollout_length, seed",
    ),
    ({"state_normalization": {"computed": {"n_rollouts": 0}}}, "env.state_normalization.computed.n_rollouts", "must be >= 1"),
    ({"state_normalization": {"computed": {"n_rollouts": 10**9}}}, "env.state_normalization.computed", "at most 100,000,000"),
]


@pytest.mark.parametrize(
    ("env", "key", "message"), BAD_ENVS, ids=[f"{key}-{index}" for index, (_, key, _) in enumerate(BAD_ENVS)]
)
def test_a_bad_own_env_section_fails_validation_in_one_line_naming_the_key(env, key, message, tmp_path, capsys):
    path = own_config(tmp_path, env)
    with pytest.raises(SystemExit) as exit_info:
        main(["validate", str(path)])
    line = one_error_line(capsys)
    assert exit_info.value.code == 2 and f"config key '{key}' " in line and message in line, line
    # train refuses it the same way, before its folder exists
    with pytest.raises(SystemExit):
        main(["train", str(path), "--out", str(tmp_path / "run")])
    assert f"config key '{key}' " in one_error_line(capsys, "sb3-fog train") and not (tmp_path / "run").exists()


def test_a_module_that_fails_on_import_says_how_in_one_line(tmp_path, capsys, monkeypatch):
    (tmp_path / "broken_envs.py").write_text("raise RuntimeError('the robot is not plugged in\\nsecond line')\n")
    monkeypatch.chdir(tmp_path)  # found from the working directory, as python -m finds modules
    path = own_config(tmp_path, {"module": "broken_envs"})
    with pytest.raises(SystemExit):
        main(["validate", str(path)])
    line = one_error_line(capsys)
    assert (
        "config key 'env.module' names a module that does not import: broken_envs: RuntimeError: the robot is not plugged in second line"
        in line
    )
