"""Hostile configs fail in one line, before any run folder exists: duplicate keys, oversized, deep,
non-UTF-8 and alias-bomb YAML, and values that pass the types but cannot train (seeds, devices,
memory, skill sizes, budgets, text)."""

import resource
import time
from pathlib import Path

import pytest

from sb3_fog.experiments import ConfigError, load_config, train
from sb3_fog.experiments import limits as limits_module
from sb3_fog.experiments import runner as runner_module
from sb3_fog.experiments.cli import main
from sb3_fog.experiments.config import MAX_CONFIG_BYTES, load_yaml, parse_assignment
from sb3_fog.experiments.limits import env_spaces, estimate_memory
from sb3_fog.experiments.runner import run_state

TINY = Path(__file__).resolve().parents[1] / "configs" / "tiny_point.yaml"


def one_error_line(capsys, prog: str) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith(f"{prog}: error: "), err
    return lines[0]


def validate_fails(capsys, path: Path) -> str:
    with pytest.raises(SystemExit) as exit_info:
        main(["validate", str(path)])
    assert exit_info.value.code == 2
    return one_error_line(capsys, "sb3-fog validate")


def tiny_with(tmp_path: Path, replace: tuple[str, str] | None = None, append: str = "") -> Path:
    """The tiny config's text, with one line replaced and lines added at the end."""
    text = TINY.read_text()
    if replace is not None:
        assert replace[0] in text
        text = text.replace(replace[0], replace[1])
    path = tmp_path / "config.yaml"
    path.write_text(text + append)
    return path


def line_of(path: Path, text: str, occurrence: int = 0) -> int:
    return [number for number, line in enumerate(path.read_text().splitlines(), 1) if line.startswith(text)][occurrence]


# ------------------------------------------------------------------------------------------- YAML
@pytest.mark.parametrize(
    ("replace", "append", "key", "first"),
    [
        (("  skill_dim: 2\n", "  skill_dim: 2\n  id: sb3_fog/Ant-v0\n"), "", "env.id", "  id: sb3_fog/PointNav-v0"),
        (None, "epochs: 1000000\n", "epochs", "epochs: 3"),
        (("  kwargs: {alpha: 0.0}\n", "  kwargs: {alpha: 0.0, alpha: 0.5}\n"), "", "score.kwargs.alpha", "  kwargs:"),
    ],
    ids=["env.id", "epochs", "flow mapping"],
)
def test_a_duplicate_key_is_refused_naming_the_key_and_both_lines(tmp_path, capsys, replace, append, key, first):
    path = tiny_with(tmp_path, replace, append)
    line = validate_fails(capsys, path)
    first_line = line_of(path, first)
    if key == "score.kwargs.alpha":
        assert f"config key '{key}' appears twice in {path}, twice on line {first_line}" in line
    else:
        second = first.split(":")[0] + ":"
        second_line = line_of(path, second, 1)
        assert f"config key '{key}' appears twice in {path}, on lines {first_line} and {second_line}" in line
    with pytest.raises(ConfigError) as error:
        load_yaml(path)
    assert error.value.key == key


def test_a_duplicate_key_in_a_set_value_is_refused():
    with pytest.raises(ConfigError, match="config key 'algo_kwargs.policy_kwargs.net_arch' appears twice in the --set value"):
        parse_assignment("algo_kwargs.policy_kwargs={net_arch: [8], net_arch: [64]}")
    assert parse_assignment("description=a: b: c") == ("description", "a: b: c")  # not YAML: a plain string


def test_yaml_merge_keys_and_equal_values_are_no_duplicates(tmp_path):
    path = tmp_path / "merge.yaml"
    path.write_text("base: &base {x: 1, y: 2}\nother:\n  <<: *base\n  x: 3\nlist: [1, 1]\n")
    assert load_yaml(path) == {"base": {"x": 1, "y": 2}, "other": {"x": 3, "y": 2}, "list": [1, 1]}


def billion_laughs(levels: int = 9, width: int = 9) -> str:
    lines = ["a0: &a0 [lol]"]
    for level in range(1, levels + 1):
        lines.append(f"a{level}: &a{level} [{', '.join([f'*a{level - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


def test_an_alias_bomb_fails_fast_in_bounded_memory(tmp_path, capsys):
    path = tmp_path / "bomb.yaml"
    path.write_text(billion_laughs())  # 9**9 = 387M strings once expanded
    peak_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    start = time.perf_counter()
    line = validate_fails(capsys, path)
    assert time.perf_counter() - start < 5
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - peak_before < 200 * 1024  # under 200 MiB more
    assert f"{path}: holds more than 100,000 values, aliases expanded" in line
    path.write_text("a: &a [*a]\n")
    assert "recursive alias" in validate_fails(capsys, path)
    # aliases of aliases nest as deep as their chain: bounded too (a copy of the config recurses that deep)
    path.write_text("a0: &a0 [x]\n" + "".join(f"a{i}: &a{i} [*a{i - 1}]\n" for i in range(1, 100)))
    assert "nests deeper than 50 levels with its aliases expanded" in validate_fails(capsys, path)


@pytest.mark.parametrize("style", ["flow", "block"])
def test_deep_nesting_fails_in_one_line(tmp_path, capsys, style):
    path = tmp_path / "deep.yaml"
    if style == "flow":
        path.write_text("name: " + "[" * 50_000 + "]" * 50_000 + "\n")
    else:
        path.write_text("".join(f"{' ' * depth}k{depth}:\n" for depth in range(60)) + " " * 60 + "v\n")
    assert f"{path}: nests deeper than 50 levels" in validate_fails(capsys, path)
    path.write_text("name: " + "[" * 40 + "]" * 40 + "\n")  # deep, but within the limit: the schema speaks
    assert "config key 'name' must be str" in validate_fails(capsys, path)


def test_a_deep_dotted_set_key_is_refused():
    with pytest.raises(ConfigError, match="nests deeper than 50 levels"):
        load_config(TINY, overrides=[f"env.kwargs.{'.'.join(['k'] * 60)}=1"])


def test_a_too_large_file_is_refused_before_it_is_parsed(tmp_path, capsys):
    path = tmp_path / "large.yaml"
    path.write_text(TINY.read_text() + "# " + "x" * MAX_CONFIG_BYTES + "\n")
    start = time.perf_counter()
    assert f"{path} is larger than 1,000,000 bytes: not a config file" in validate_fails(capsys, path)
    assert time.perf_counter() - start < 2


def test_non_utf8_bytes_are_refused_in_one_line(tmp_path, capsys):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(TINY.read_bytes().replace(b"description: FoG", b"description: F\xe9G"))
    offset = TINY.read_bytes().index(b"description: FoG") + len("description: F")
    assert f"{path} is not UTF-8 text (byte 0xe9 at offset {offset})" in validate_fails(capsys, path)


def test_invalid_yaml_is_one_line(tmp_path, capsys):
    path = tiny_with(tmp_path, append="eval: [1, 2\n")
    assert f"{path} is not valid YAML: " in validate_fails(capsys, path)


# --------------------------------------------------------------------------------- values that fit
BAD_VALUES = [
    (["seed=4294967296"], "seed", "must be <= 4,294,967,295 (numpy takes 32-bit seeds)"),
    (["eval.seed=4294967296"], "eval.seed", "must be <= 4,294,967,295"),
    (["algo_kwargs.device=tpu"], "algo_kwargs.device", "names no torch device: 'tpu'"),
    (["algo_kwargs.device=meta"], "algo_kwargs.device", "names the torch device type 'meta'"),
    (["algo_kwargs.device=0"], "algo_kwargs.device", "must be a device name"),
    (["algo_kwargs.buffer_size=1000000000000"], "algo_kwargs.buffer_size", "makes the run need about 50.9 TiB of memory"),
    (
        ["algo_kwargs.policy_kwargs={net_arch: [1000000, 1000000]}"],
        "algo_kwargs.policy_kwargs.net_arch",
        "makes the run need about",
    ),
    (["algo_kwargs.phi_net_arch=[1000000, 1000000]"], "algo_kwargs.phi_net_arch", "makes the run need about"),
    (["env.skill_dim=1000000000"], "env.skill_dim", "must be <= 1,024, got 1,000,000,000"),
    (["env.n_envs=100000"], "env.n_envs", "must be <= 1,024"),
    (["eval.n_skills=1000000"], "eval.n_skills", "must be <= 1,024"),
    (["eval.video_skills=1000000"], "eval.video_skills", "must be <= 1,024"),
    (["epochs=1000000000000"], "epochs", "must be <= 10,000,000"),
    (["epochs=10000000", "trajectories_per_epoch=1000"], "epochs", "makes a budget of 500,000,000,000 env steps"),
    (["epochs=null", "total_timesteps=100000000000"], "total_timesteps", "must be <= 10,000,000,000"),
    (["torch_threads=1000000"], "torch_threads", "must be <= 1,024"),
    (["description=" + "x" * 10_001], "description", "is 10,001 characters long; at most 10,000"),
    (["env.kwargs={start_noise: " + "y" * 20_000 + "}"], "env.kwargs.start_noise", "is 20,000 characters long"),
    (["name=" + "n" * 101], "name", "is 101 characters long; at most 100 (it names folders)"),
    (["score={name: clip, kwargs: {intentions: [[a, b]], device: tpu}}"], "score.kwargs.device", "names no torch device"),
]


@pytest.mark.parametrize(("overrides", "key", "message"), BAD_VALUES, ids=[key for _, key, _ in BAD_VALUES])
def test_values_that_cannot_train_fail_validation_naming_the_key(overrides, key, message):
    with pytest.raises(ConfigError) as error:
        load_config(TINY, overrides=overrides)
    assert error.value.key == key and f"config key '{key}' {message}" in str(error.value)
    assert len(str(error.value)) < 500  # a long value is not echoed


def test_the_memory_estimate_names_the_estimate_and_the_memory(monkeypatch):
    config = load_config(TINY)
    estimate = estimate_memory(config, *env_spaces(config.env))
    # 5,000 transitions of (2 states + 2 skills) float32 observations, twice (next observations), 2 actions, 4 scalars
    assert (estimate.transitions, estimate.transition_bytes) == (5000, 2 * 4 * 4 + 2 * 4 + 4 * 4)
    monkeypatch.setattr(limits_module, "machine_memory", lambda: estimate.total_bytes - 1)
    with pytest.raises(ConfigError) as error:
        load_config(TINY)
    assert error.value.key == "algo_kwargs.buffer_size"
    assert f"about {limits_module.format_bytes(estimate.total_bytes)} of memory" in str(error.value)
    assert f"more than this machine's {limits_module.format_bytes(estimate.total_bytes - 1)}" in str(error.value)
    monkeypatch.setattr(limits_module, "machine_memory", lambda: estimate.total_bytes)
    assert load_config(TINY).name == "tiny_point"


@pytest.mark.parametrize("device", ["cpu", "auto", "cuda", "cuda:0", "cpu:0"], ids=["cpu", "auto", "cuda", "cuda:0", "cpu:0"])
def test_devices_torch_knows_pass(device):
    # without CUDA, SB3 trains a cuda config on the CPU: the GPU profiles validate anywhere
    assert load_config(TINY, overrides=[f"algo_kwargs.device={device}"]).algo_kwargs["device"] == device


def test_a_gpu_index_the_machine_lacks_is_refused(monkeypatch):
    monkeypatch.setattr(limits_module.th.cuda, "is_available", lambda: True)
    monkeypatch.setattr(limits_module.th.cuda, "device_count", lambda: 2)
    assert load_config(TINY, overrides=["algo_kwargs.device=cuda:1"])
    with pytest.raises(ConfigError, match=r"'algo_kwargs.device' names GPU 2, but this machine has 2 \(cuda:0 to cuda:1\)"):
        load_config(TINY, overrides=["algo_kwargs.device=cuda:2"])
    monkeypatch.setattr(limits_module.th.backends.mps, "is_available", lambda: False)
    with pytest.raises(ConfigError, match="names mps, which is not available on this machine"):
        load_config(TINY, overrides=["algo_kwargs.device=mps"])


# ---------------------------------------------------------------------------------- no run folder
@pytest.mark.parametrize(
    "bad",
    [
        "seed=4294967296",
        "algo_kwargs.device=tpu",
        "algo_kwargs.buffer_size=1000000000000",
        "env.skill_dim=1000000000",
        "epochs=1000000000000",
    ],
)
def test_train_writes_no_folder_for_a_config_that_cannot_train(tmp_path, bad):
    run = tmp_path / "run"
    config = load_config(TINY, overrides=[bad], validate=False)  # as a Python caller may build it
    with pytest.raises(ConfigError):
        train(config, run)
    assert not run.exists()


def test_a_retry_with_a_fixed_config_trains_after_a_refused_one(tmp_path, capsys):
    run = tmp_path / "run"
    with pytest.raises(SystemExit) as exit_info:
        main(["train", str(TINY), "--out", str(run), "--set", "seed=4294967296"])
    assert exit_info.value.code == 2 and "config key 'seed'" in one_error_line(capsys, "sb3-fog train")
    assert not run.exists()
    assert main(["train", str(TINY), "--out", str(run), "--set", "seed=4294967295", "--set", "epochs=1"]) == 0
    assert run_state(run) == "finished"


def test_a_run_that_fails_before_its_model_exists_leaves_nothing_that_blocks_a_retry(tmp_path, monkeypatch):
    # what validation cannot see (a score's weights, an env's renderer) fails when built: config.yaml waits for the model
    run = tmp_path / "run"

    def unbuildable(*args, **kwargs):
        raise RuntimeError("the env cannot start")

    with monkeypatch.context() as patch:
        patch.setattr(runner_module, "build_train_env", unbuildable)
        with pytest.raises(RuntimeError, match="cannot start"):
            train(load_config(TINY, overrides=["epochs=1"]), run)
    assert run_state(run) is None and [path.name for path in run.iterdir()] == [".lock"]
    assert train(load_config(TINY, overrides=["epochs=1", "eval.every=0"]), run).trained
