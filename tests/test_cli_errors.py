"""The command lines report a misbehaving score or renderer as one line on stderr (no traceback), with a non-zero exit,
and a MuJoCo GL backend that cannot start as the RenderingBackendError the README promises, after the metrics."""

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import tiny_fog
from gymnasium.envs.mujoco.mujoco_rendering import MujocoRenderer

import sb3_fog.envs.rendering
from sb3_fog import FoGWrapper
from sb3_fog.applications.cli_errors import reported_errors
from sb3_fog.envs.rendering import RenderingBackendError
from sb3_fog.evaluation.video import record_skill_video
from sb3_fog.experiments.cli import main as sb3_fog_main
from sb3_fog.extras import MissingExtra
from sb3_fog.judge.__main__ import main as judge_main

TINY = Path(__file__).resolve().parents[1] / "configs" / "tiny_point.yaml"


def one_error_line(capsys, prog: str, what: str) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith(f"{prog}: error: {what}"), err
    return lines[0]


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    """A HalfCheetah and a point model, saved."""
    folder = tmp_path_factory.mktemp("models")
    cheetah = FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0", max_episode_steps=10), skill_dim=2, phi_net_arch=(8,))
    tiny_fog(cheetah).save(folder / "cheetah.zip")
    tiny_fog(FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, phi_net_arch=(8,))).save(folder / "point.zip")
    return folder


def score_file(tmp_path: Path, body: str) -> str:
    path = tmp_path / "score.py"
    path.write_text(body)
    return f"score={{name: llm_file, kwargs: {{path: {path}}}}}"


@pytest.mark.parametrize(
    ("body", "what"),
    [
        ("import os\n\ndef score(state):\n    return 1.0\n", "ScoreRejected: the score function was rejected: "),
        ("def score(state):\n    return 2.0\n", "ScoreError: score 'score'"),
    ],
)
def test_train_reports_a_rejected_or_failing_score_in_one_line(tmp_path, capsys, body, what):
    arguments = ["train", str(TINY), "--out", str(tmp_path / "run"), "--set", "epochs=1", "--set", score_file(tmp_path, body)]
    with pytest.raises(SystemExit) as exit_info:
        sb3_fog_main(arguments)
    assert exit_info.value.code == 1
    line = one_error_line(capsys, "sb3-fog train", what)
    assert "--- the code ---" not in line


def test_judge_export_of_an_env_that_cannot_render_is_one_line(models, tmp_path, capsys):
    point = str(models / "point.zip")
    arguments = [
        "export",
        "--model",
        "A",
        point,
        "--model",
        "B",
        point,
        "--env",
        "sb3_fog/PointNav-v0",
        "--intention",
        "north",
        "--pairs",
        "1",
        "--out",
        str(tmp_path / "study"),
    ]
    with pytest.raises(SystemExit) as exit_info:
        judge_main(arguments)
    assert exit_info.value.code == 1
    one_error_line(capsys, "sb3-fog judge export", "RenderingUnavailable: sb3_fog/PointNav-v0 cannot render")


def test_a_missing_backend_keeps_the_metrics_and_raises_rendering_backend_error(models, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    monkeypatch.setattr(sb3_fog.envs.rendering, "backend_available", lambda backend: False)  # libOSMesa not installed
    out = tmp_path / "eval"
    with pytest.raises(SystemExit) as exit_info:
        sb3_fog_main(
            [
                "eval",
                str(models / "cheetah.zip"),
                "--env",
                "sb3_fog/HalfCheetah-v0",
                "--n-skills",
                "2",
                "--video-skills",
                "1",
                "--out",
                str(out),
            ]
        )
    assert exit_info.value.code == 1
    one_error_line(capsys, "sb3-fog eval", "RenderingBackendError: MUJOCO_GL='osmesa', but the osmesa libraries")
    report = json.loads((out / "metrics.json").read_text())  # written before the video was tried
    assert "state_coverage" in report["metrics"] and "video" not in report["files"]


def test_a_bogus_backend_in_judge_export_is_one_line(models, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "bogus")
    cheetah = str(models / "cheetah.zip")
    with pytest.raises(SystemExit) as exit_info:
        judge_main(
            [
                "export",
                "--model",
                "A",
                cheetah,
                "--model",
                "B",
                cheetah,
                "--env",
                "sb3_fog/HalfCheetah-v0",
                "--intention",
                "twisted",
                "--pairs",
                "1",
                "--out",
                str(tmp_path / "study"),
            ]
        )
    assert exit_info.value.code == 1
    one_error_line(capsys, "sb3-fog judge export", "RenderingBackendError: MUJOCO_GL='bogus' is not a MuJoCo")


def test_an_opengl_error_at_the_first_frame_is_a_rendering_backend_error(monkeypatch, tmp_path):
    class NullFunctionError(RuntimeError):  # what PyOpenGL raises when a backend's library is missing
        pass

    def broken(self, *args, **kwargs):
        raise NullFunctionError("Attempt to call an undefined function OSMesaCreateContextExt")

    monkeypatch.setattr(MujocoRenderer, "render", broken)
    env = FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=2)
    model = tiny_fog(env)
    make = lambda: gym.make("sb3_fog/HalfCheetah-v0", render_mode="rgb_array", max_episode_steps=3)  # noqa: E731
    with pytest.raises(
        RenderingBackendError, match="rendering sb3_fog/HalfCheetah-v0 failed with MUJOCO_GL=.*NullFunctionError"
    ):
        record_skill_video(model, make, model.skill_space.evaluation_skills(1, np.random.default_rng(0)), tmp_path / "v.gif")
    assert not (tmp_path / "v.gif").exists()


def test_a_bogus_backend_stops_eval_with_one_line_before_mujoco_is_imported(models, tmp_path):
    # MuJoCo checks MUJOCO_GL when it is imported, which only a fresh process shows
    environment = {**os.environ, "MUJOCO_GL": "bogus"}
    command = [
        sys.executable,
        "-m",
        "sb3_fog",
        "eval",
        str(models / "cheetah.zip"),
        "--env",
        "sb3_fog/HalfCheetah-v0",
        "--n-skills",
        "2",
        "--video-skills",
        "0",
        "--out",
        str(tmp_path / "eval"),
    ]
    result = subprocess.run(command, env=environment, capture_output=True, text=True, timeout=300)
    assert result.returncode == 1 and "Traceback" not in result.stderr, result.stderr
    assert "RenderingBackendError: MUJOCO_GL='bogus' is not a MuJoCo GL backend" in result.stderr


def test_validate_with_a_bogus_backend_is_one_line(tmp_path):
    # Validating a MuJoCo env's config imports mujoco, which reads MUJOCO_GL: a fresh process, since this
    # one has imported mujoco already.
    config = Path(__file__).resolve().parents[1] / "configs" / "halfcheetah_noflip.yaml"
    result = subprocess.run(
        [sys.executable, "-m", "sb3_fog", "validate", str(config), "--profile", "cpu"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env={**os.environ, "MUJOCO_GL": "bogus"},
    )
    lines = [line for line in result.stderr.splitlines() if line.strip() and "WARNING" not in line]
    assert result.returncode != 0 and "Traceback" not in result.stderr, result.stderr
    assert lines[-1].startswith("sb3-fog validate: error: RenderingBackendError: MUJOCO_GL='bogus'"), result.stderr


def test_a_feature_without_its_extra_is_one_line(capsys):
    with pytest.raises(SystemExit) as exit_info, reported_errors("sb3-fog report"):
        raise MissingExtra("Bootstrap intervals of reports", "scipy")
    assert exit_info.value.code == 1
    one_error_line(
        capsys, "sb3-fog report", 'MissingExtra: Bootstrap intervals of reports need scipy: pip install "sb3-fog[report]"'
    )
