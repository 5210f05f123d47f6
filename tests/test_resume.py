"""Run folders that survive damage and misuse: damaged checkpoints, unfinished runs, two trainers, a killed sweep driver."""

import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
import yaml
from conftest import KillAt, Killed

from sb3_fog.experiments import RunExistsError, load_config, train
from sb3_fog.experiments.checkpoints import CheckpointError, EpochCheckpointCallback, checkpoint_candidates
from sb3_fog.experiments.cli import main
from sb3_fog.experiments.config import plain
from sb3_fog.experiments.locking import LOCK_FILE, RunLockedError, is_locked, run_lock
from sb3_fog.experiments.resume import CheckpointWarning
from sb3_fog.experiments.runner import run_state
from sb3_fog.experiments.sweep import run_one, run_status

TINY = Path(__file__).resolve().parents[1] / "configs" / "tiny_point.yaml"  # 3 epochs of 400 steps
# checkpoints at 400 and 800 (both kept), evaluations at every multiple of 400
OVERRIDES = ["keep_checkpoints=2", "eval.every=400"]


def evaluation_steps(run: Path) -> list[int]:
    return [json.loads(line)["timesteps"] for line in (run / "eval" / "evaluations.jsonl").read_text().splitlines()]


@pytest.fixture(scope="module")
def killed_run(tmp_path_factory):
    """A run killed at step 950: checkpoints at 400 and 800, evaluations at 400 and 800."""
    run = tmp_path_factory.mktemp("killed") / "run"
    with pytest.raises(Killed):
        train(load_config(TINY, overrides=OVERRIDES), run, callbacks=[KillAt(950)])
    assert evaluation_steps(run) == [400, 800]
    return run


def copy_of(killed_run: Path, tmp_path: Path) -> Path:
    run = tmp_path / "run"
    shutil.copytree(killed_run, run)
    return run


def cut(path: Path, keep: float = 0.5) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * keep)])


def garble(path: Path) -> None:
    """Damage inside a file that only loading it finds: its ends stay as they were."""
    data = bytearray(path.read_bytes())
    data[2 : len(data) // 2] = b"\x00" * (len(data) // 2 - 2)
    path.write_bytes(bytes(data))


def resume(run: Path) -> dict:
    return train(load_config(TINY, overrides=OVERRIDES), run, resume=True).report


def test_an_empty_latest_json_resumes_from_the_newest_intact_checkpoint_on_the_absolute_schedule(killed_run, tmp_path):
    run = copy_of(killed_run, tmp_path)
    (run / "checkpoints" / "latest.json").write_text("")
    with pytest.warns(CheckpointWarning, match="latest.json is empty"):
        report = resume(run)
    assert report["run"]["resumed_from"] == 800 and report["total_timesteps"] == 1200
    # every multiple of eval.every from step 0, the final one (1200) included: one learning curve
    assert evaluation_steps(run) == [400, 800, 1200]
    assert report["wall_clock_s"] > report["run"]["session_wall_clock_s"]  # the manifest kept the first session's


@pytest.mark.parametrize("damage", ["cut model", "cut buffer", "missing model", "garbled buffer"])
def test_a_damaged_newest_checkpoint_falls_back_to_the_older_one_and_says_so(killed_run, tmp_path, damage):
    run = copy_of(killed_run, tmp_path)
    folder = run / "checkpoints"
    model, buffer = folder / "model_800_steps.zip", folder / "model_replay_buffer_800_steps.pkl"
    if damage == "cut model":
        cut(model)
    elif damage == "cut buffer":
        cut(buffer)
    elif damage == "missing model":
        model.unlink()
    else:  # damage inside the file: only loading it finds it
        garble(buffer)
    with pytest.warns(CheckpointWarning, match="model_800_steps|model_replay_buffer_800_steps"):
        report = resume(run)
    assert report["run"]["resumed_from"] == 400 and report["total_timesteps"] == 1200
    assert evaluation_steps(run) == [400, 800, 1200]


def test_no_intact_checkpoint_stops_with_an_error_naming_the_files_and_deletes_nothing(killed_run, tmp_path, capsys):
    run = copy_of(killed_run, tmp_path)
    folder = run / "checkpoints"
    for steps in (400, 800):
        cut(folder / f"model_{steps}_steps.zip")
    before = sorted(path.name for path in folder.iterdir())
    with pytest.raises(CheckpointError, match="model_400_steps.zip.*truncated") as error:
        resume(run)
    assert "model_800_steps.zip" in str(error.value) and f"delete {folder}" in str(error.value)
    assert sorted(path.name for path in folder.iterdir()) == before and not (run / "metrics.json").exists()
    with pytest.raises(SystemExit) as exit_info:
        main(["train", str(TINY), "--out", str(run), "--resume", *[f"--set={item}" for item in OVERRIDES]])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "no intact checkpoint" in err and "Traceback" not in err


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    """A run finished after one epoch (400 steps), with its final checkpoint at 400."""
    run = tmp_path_factory.mktemp("finished") / "run"
    train(load_config(TINY, overrides=["epochs=1", "eval.every=0"]), run)
    return run


@pytest.mark.parametrize("damage", ["garbled buffer", "cut buffer"])
def test_a_failed_resume_of_a_finished_run_leaves_its_folder_byte_for_byte(finished_run, tmp_path, damage):
    # A larger budget trains on from the final checkpoint; a checkpoint that does not load must leave the
    # results and the config as they were, and the folder still counted as finished.
    run = copy_of(finished_run, tmp_path)
    buffer = run / "checkpoints" / "model_replay_buffer_400_steps.pkl"
    if damage == "garbled buffer":
        garble(buffer)
    else:
        cut(buffer)
    before = {path.relative_to(run): path.read_bytes() for path in run.rglob("*") if path.is_file() and path.name != LOCK_FILE}
    with pytest.raises(CheckpointError, match="model_replay_buffer_400_steps.pkl"):
        train(load_config(TINY, overrides=["epochs=3", "eval.every=0"]), run, resume=True)
    after = {path.relative_to(run): path.read_bytes() for path in run.rglob("*") if path.is_file() and path.name != LOCK_FILE}
    assert after.keys() == before.keys()
    assert after[Path("metrics.json")] == before[Path("metrics.json")]
    assert after[Path("config.yaml")] == before[Path("config.yaml")]
    assert after == before and run_state(run) == "finished"


@pytest.mark.parametrize(
    ("record", "problem"),
    [
        ('{"wall_clock_s": "abc"}', "checkpoint_800_steps.json records wall_clock_s 'abc', not a number of seconds"),
        ('{"wall_clock_s": -1.0}', "checkpoint_800_steps.json records wall_clock_s -1.0"),
        ('{"wall_clock_s": NaN}', "checkpoint_800_steps.json records wall_clock_s nan"),
        ('{"wall_clock_s": true}', "checkpoint_800_steps.json records wall_clock_s True"),
        ("[1, 2", "checkpoint_800_steps.json is empty or not a JSON object"),
    ],
    ids=["string", "negative", "nan", "bool", "not json"],
)
def test_a_manifest_with_a_bad_value_is_damage_like_any_other(tmp_path, record, problem):
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    for steps in (400, 800):
        fake_pair(folder, steps)
        (folder / f"checkpoint_{steps}_steps.json").write_text(json.dumps({"timesteps": steps, "wall_clock_s": 12.5}))
    (folder / "checkpoint_800_steps.json").write_text(record)
    intact, problems = checkpoint_candidates(folder)
    assert [(checkpoint.timesteps, checkpoint.wall_clock_s) for checkpoint in intact] == [(400, 12.5)]
    assert len(problems) == 1 and problems[0].startswith(problem)
    # A pair saved before manifests existed takes its time from latest.json: a bad one there is damage too.
    (folder / "checkpoint_400_steps.json").unlink()
    (folder / "latest.json").write_text(json.dumps({"timesteps": 400, "wall_clock_s": "abc"}))
    intact, problems = checkpoint_candidates(folder)
    assert intact == [] and "latest.json records wall_clock_s 'abc'" in problems[-1]


def test_a_bad_wall_clock_in_the_newest_manifest_falls_back_and_all_bad_stops_without_a_traceback(
    killed_run, tmp_path, capsys
):
    run = copy_of(killed_run, tmp_path)
    folder = run / "checkpoints"
    for steps in (800, 400):
        record = json.loads((folder / f"checkpoint_{steps}_steps.json").read_text())
        (folder / f"checkpoint_{steps}_steps.json").write_text(json.dumps({**record, "wall_clock_s": "abc"}))
        if steps == 800:
            with pytest.warns(CheckpointWarning, match="checkpoint_800_steps.json records wall_clock_s 'abc'"):
                report = resume(copy_of(run, tmp_path / "first"))
            assert report["run"]["resumed_from"] == 400 and report["total_timesteps"] == 1200
    with pytest.raises(SystemExit) as exit_info:
        main(["train", str(TINY), "--out", str(run), "--resume", *[f"--set={item}" for item in OVERRIDES]])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "no intact checkpoint" in err and "wall_clock_s 'abc'" in err
    assert "Traceback" not in err and not (run / "metrics.json").exists()


def test_a_finished_run_whose_step_count_is_no_number_is_reported_as_damaged(finished_run, tmp_path):
    run = copy_of(finished_run, tmp_path)
    report = json.loads((run / "metrics.json").read_text())
    (run / "metrics.json").write_text(json.dumps({**report, "total_timesteps": "abc"}))
    with pytest.raises(RunExistsError, match="metrics.json is damaged .*total_timesteps is 'abc'"):
        train(load_config(TINY, overrides=["epochs=3", "eval.every=0"]), run, resume=True)


def fake_pair(folder: Path, steps: int, intact: bool = True) -> None:
    with zipfile.ZipFile(folder / f"model_{steps}_steps.zip", "w") as archive:
        archive.writestr("data", "{}")
    buffer = pickle.dumps(list(range(100)), protocol=pickle.HIGHEST_PROTOCOL)
    (folder / f"model_replay_buffer_{steps}_steps.pkl").write_bytes(buffer if intact else buffer[:-5])


def test_pruning_never_removes_the_last_intact_pair(tmp_path):
    folder = tmp_path / "checkpoints"
    folder.mkdir()
    fake_pair(folder, 400)
    fake_pair(folder, 800, intact=False)  # newest, but its buffer was cut
    (folder / "model_1200_steps.zip.part").write_bytes(b"half")  # a save that was killed
    EpochCheckpointCallback(every=400, save_path=folder, keep=1)._prune()
    intact, problems = checkpoint_candidates(folder)
    assert [checkpoint.timesteps for checkpoint in intact] == [400]
    assert problems == ["model_replay_buffer_800_steps.pkl does not end as a pickle does: truncated?"]
    assert not (folder / "model_1200_steps.zip.part").exists()
    fake_pair(folder, 1200)
    EpochCheckpointCallback(every=400, save_path=folder, keep=1)._prune()
    assert sorted(path.name for path in folder.iterdir()) == ["model_1200_steps.zip", "model_replay_buffer_1200_steps.pkl"]


def test_an_unfinished_run_without_checkpoints_is_refused_without_resume(tmp_path):
    config = load_config(TINY, overrides=["checkpoint_every=0", "eval.every=100"])
    run = tmp_path / "run"
    with pytest.raises(Killed):
        train(config, run, callbacks=[KillAt(250)])
    with pytest.raises(RunExistsError, match=r"\(unfinished\): pass --resume"):
        train(config, run)
    with pytest.warns(CheckpointWarning, match="no checkpoint: training its run again from step 0"):
        report = train(config, run, resume=True).report
    assert report["run"]["resumed_from"] is None
    assert evaluation_steps(run) == list(range(100, 1201, 100))  # the first session's lines are gone, none twice

    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / LOCK_FILE).write_text("999999999\n")  # left by a process that is gone: it must not block
    assert train(config, empty).trained


def test_a_locked_run_folder_refuses_a_second_trainer(tmp_path):
    config = load_config(TINY, overrides=["epochs=1"])
    run = tmp_path / "run"
    with run_lock(run):
        assert is_locked(run) and run_status(run) == "running"
        with pytest.raises(RunLockedError, match=f"{run} is locked: process {os.getpid()}"):
            train(config, run)
        with pytest.raises(RuntimeError, match="RunLockedError"):  # a sweep worker: no error.txt in another's run
            run_one(plain(config.to_dict()), str(run), {}, os.getcwd())
        assert not (run / "error.txt").exists()
    assert not is_locked(run) and train(config, run).trained


def _wait_for(predicate, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.2)
    return False


def _where(pid: int) -> str:
    """What a process is doing, for a failure message: its state and the kernel function it waits in."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        wchan = Path(f"/proc/{pid}/wchan").read_text().strip() or "-"
    except OSError:
        return f"driver {pid} gone"
    return f"driver {pid} state {state}, waiting in {wchan}"


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")  # a zombie has died (nobody may reap it in a container)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_sweep_workers_die_with_their_driver(tmp_path, how):
    sweep = tmp_path / "sweep.yaml"
    long = {"epochs": 10_000, "eval.every": 0, "checkpoint_every": 0}
    sweep.write_text(yaml.safe_dump({"name": "long", "base": str(TINY), "seeds": [0], "overrides": long}))
    run = tmp_path / "out" / "default-fog-seed0"
    driver = subprocess.Popen(
        [sys.executable, "-m", "sb3_fog", "sweep", str(sweep), "--out", str(tmp_path / "out"), "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        # As from a terminal: a suite run in the background (nohup, "&") passes SIGINT on as ignored,
        # and Python then leaves it ignored, so Ctrl-C would never reach the driver.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        assert _wait_for(lambda: is_locked(run), 120), "the worker did not start training"
        worker = int((run / LOCK_FILE).read_text())
        assert worker != driver.pid and _alive(worker)
        driver.send_signal(how)  # the driver only, not its process group
        assert _wait_for(lambda: not _alive(worker), 30), f"the worker outlived its driver ({_where(driver.pid)})"
        # a rerun may train the folder now (the lock goes with the last of the worker's threads)
        assert _wait_for(lambda: not is_locked(run), 10)
    finally:
        driver.kill()
        driver.wait()


def test_only_damaged_files_fall_back_other_load_errors_stop_the_resume(tmp_path):
    # Falling back to an older checkpoint retrains steps and overwrites the newer files: only when the
    # newer files are damaged, never for an error that is not theirs (memory, device, a wrong env).
    from sb3_fog.experiments.checkpoints import Checkpoint
    from sb3_fog.experiments.resume import is_damage, load_newest

    assert is_damage(zipfile.BadZipFile("cut")) and is_damage(EOFError()) and is_damage(pickle.UnpicklingError("x"))
    assert is_damage(RuntimeError("PytorchStreamReader failed reading zip archive"))
    assert not is_damage(MemoryError()) and not is_damage(ValueError("normalises states differently"))
    newer = Checkpoint(2000, tmp_path / "model_2000_steps.zip", tmp_path / "buffer_2000.pkl", 0.0)
    older = Checkpoint(1000, tmp_path / "model_1000_steps.zip", tmp_path / "buffer_1000.pkl", 0.0)

    def out_of_memory(checkpoint):
        if checkpoint is newer:
            raise MemoryError("buffer too large")
        return "older model"

    with pytest.raises(MemoryError):
        load_newest([newer, older], out_of_memory, tmp_path)

    def damaged(checkpoint):
        if checkpoint is newer:
            raise EOFError("cut short")
        return "older model"

    with pytest.warns(CheckpointWarning, match="model_2000_steps.zip"):
        assert load_newest([newer, older], damaged, tmp_path) == ("older model", older)


def test_the_session_log_says_which_host_and_code_trained_which_steps(killed_run, tmp_path):
    from sb3_fog.experiments.sessions import SESSIONS_FILE, read_sessions, trained_steps

    run = copy_of(killed_run, tmp_path)
    killed = read_sessions(run)
    # the killed session: a start at 0 and its two checkpoints, no end (steps 800-950 are trained again)
    assert [(r["event"], r["steps"]) for r in killed] == [("start", 0), ("checkpoint", 400), ("checkpoint", 800)]
    before = (run / SESSIONS_FILE).read_bytes()
    report = resume(run)
    after = (run / SESSIONS_FILE).read_bytes()
    assert after.startswith(before)  # appended, never rewritten
    spans = trained_steps(run)
    assert [(first, last) for _, first, last in spans] == [(0, 800), (800, 1200)]
    start = spans[1][0]
    assert start["host"] and start["cpu"] and start["cores"] >= 1 and start["torch"]
    assert start["packages"]["numpy"] and start["packages"]["stable-baselines3"] and start["packages"]["mujoco"]
    assert start["code"]["version"] and start["code"]["path"].endswith("sb3_fog")
    # run from this repository's checkout: the commit is recorded (None only outside a git checkout)
    assert start["code"]["commit"] is None or len(start["code"]["commit"]) == 40
    assert [(s["from_step"], s["to_step"]) for s in report["run"]["sessions"]] == [(0, 800), (800, 1200)]
    assert run_state(tmp_path / "empty") is None
    lone = tmp_path / "lone"
    lone.mkdir()
    (lone / SESSIONS_FILE).write_text("")
    assert run_state(lone) == "unfinished"  # a session log alone is a run: train refuses it without resume
    (run / SESSIONS_FILE).write_bytes(after + b'{"event": "start", "ses')  # a line cut by a crash is skipped
    assert len(trained_steps(run)) == 2
