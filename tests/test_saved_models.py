import json

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
import pytest
from conftest import tiny_fog
from stable_baselines3 import SAC

from sb3_fog import FoGWrapper
from sb3_fog.applications.saved_models import main, named_region
from sb3_fog.envs import LAYOUTS
from sb3_fog.scores import halfcheetah_not_flipped


def short_env(env_id, skill_dim, steps=20, score=None):
    return FoGWrapper(gym.make(env_id, max_episode_steps=steps), skill_dim=skill_dim, phi_net_arch=(8,), score=score)


@pytest.fixture(scope="module")
def cheetah_model(tmp_path_factory):
    path = tmp_path_factory.mktemp("models") / "fog_cheetah.zip"
    env = short_env("sb3_fog/HalfCheetah-v0", skill_dim=4, score=halfcheetah_not_flipped())
    tiny_fog(env).learn(160).save(path)
    return path


def test_cli_writes_metrics_figure_and_video(cheetah_model, tmp_path, capsys):
    out = tmp_path / "eval"
    # the skill space comes from the model; the path may omit .zip as in SB3
    main(
        [
            str(cheetah_model.with_suffix("")),
            "--env",
            "sb3_fog/HalfCheetah-v0",
            "--n-skills",
            "4",
            "--video-skills",
            "2",
            "--max-episode-steps",
            "20",
            "--score",
            "halfcheetah_not_flipped",
            "--region",
            "east",
            "--out",
            str(out),
        ]
    )
    report = json.loads((out / "metrics.json").read_text())
    assert set(report["metrics"]) == {
        "state_coverage",
        "flip_percentage",
        "upside_down_percentage",
        "mean_max_abs_pitch",
        "region_share",
        "region_state_share",
        "safe_state_coverage",
        "mean_score",
        "mean_episode_length",
    }
    assert report["metrics"]["mean_episode_length"] == 20.0
    assert report["settings"]["skill_space"] == "ContinuousSkills(dim=4)" and report["settings"]["algo"] == "FoG"
    assert report["files"] == {"figure": "skills.png", "video": "skills.mp4"}
    assert iio.imread(out / "skills.png").ndim == 3
    assert iio.imread(out / "skills.mp4", plugin="FFMPEG").shape[0] == 21
    printed = capsys.readouterr().out
    assert "state_coverage" in printed and "flip_percentage" in printed


def test_cli_gif_video(cheetah_model, tmp_path):
    main(
        [
            str(cheetah_model),
            "--env",
            "sb3_fog/HalfCheetah-v0",
            "--n-skills",
            "2",
            "--video-skills",
            "1",
            "--video-format",
            "gif",
            "--max-episode-steps",
            "10",
            "--out",
            str(tmp_path),
        ]
    )
    frames = iio.imread(tmp_path / "skills.gif", plugin="pillow")
    assert frames.ndim == 4 and frames.shape[-1] in (3, 4)


def test_cli_sac_model_on_the_point_env_needs_the_skill_dim_and_skips_video(tmp_path, capsys):
    path = tmp_path / "sac_point.zip"
    SAC("MlpPolicy", short_env("sb3_fog/PointNav-v0", skill_dim=2), policy_kwargs={"net_arch": [8]}, device="cpu").save(path)
    base = [str(path), "--env", "sb3_fog/PointNav-v0", "--n-skills", "4", "--out", str(tmp_path / "eval")]
    with pytest.raises(SystemExit) as exit_info:
        main(base)
    assert exit_info.value.code == 2 and "--skill-dim" in capsys.readouterr().err
    main([*base, "--skill-dim", "2", "--region", "north"])
    assert "video skipped" in capsys.readouterr().err
    report = json.loads((tmp_path / "eval" / "metrics.json").read_text())
    assert {"region_share", "safe_state_coverage"} <= set(report["metrics"]) and "flip_percentage" not in report["metrics"]
    assert report["files"] == {"figure": "skills.png"} and report["settings"]["algo"] == "SAC"


@pytest.mark.parametrize(
    "arguments, message",
    [
        (["missing.zip", "--env", "sb3_fog/HalfCheetah-v0"], "model file not found"),
        (["MODEL", "--env", "sb3_fog/NoSuchEnv-v0"], "unknown env id"),
        (["MODEL", "--env", "sb3_fog/HalfCheetah-v0", "--region", "north"], "needs a y coordinate"),
        (["MODEL", "--env", "sb3_fog/HalfCheetah-v0", "--skill-dim", "2"], "contradicts the model"),
        (["MODEL", "--env", "sb3_fog/PointNav-v0"], "wrong env or skills"),
        (["MODEL", "--env", "sb3_fog/HalfCheetah-v0", "--region", "up"], "invalid choice"),
        (["MODEL", "--env", "sb3_fog/HalfCheetah-v0", "--algo", "sac"], "holds a FoG model, not sac's SAC"),
        (["MODEL", "--env", "sb3_fog/HalfCheetah-v0", "--algo", "nope"], "invalid choice"),
    ],
)
def test_cli_reports_bad_input(cheetah_model, tmp_path, capsys, arguments, message):
    arguments = [str(cheetah_model) if a == "MODEL" else a for a in arguments]
    with pytest.raises(SystemExit) as exit_info:
        main([*arguments, "--out", str(tmp_path)])
    assert exit_info.value.code == 2 and message in capsys.readouterr().err


def test_named_regions():
    region = named_region("north", LAYOUTS["sb3_fog/Ant-v0"])
    assert region(np.array([[0.5, 0.5], [0.5, -0.5]])).tolist() == [True, False]
    with pytest.raises(ValueError, match="unknown region"):
        named_region("up", LAYOUTS["sb3_fog/Ant-v0"])


def test_a_metra_file_is_detected_and_loaded_as_metra(tmp_path):
    import gymnasium as gym
    from conftest import tiny_fog

    from sb3_fog import METRA, FoGWrapper
    from sb3_fog.applications.saved_models import detect_algorithm, load_model

    tiny_fog(FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2), algorithm=METRA).save(tmp_path / "metra.zip")
    assert detect_algorithm(tmp_path / "metra.zip") == "metra"
    assert type(load_model(tmp_path / "metra.zip")) is METRA


def test_the_figure_names_method_steps_coverage_flips_and_cpu(cheetah_model, tmp_path, monkeypatch):
    """As the demo's panels do: not just "model on ENV"."""
    from sb3_fog.applications import saved_models
    from sb3_fog.evaluation.reevaluation import cpu_name

    titles = []
    plot = saved_models.plot_skill_trajectories
    monkeypatch.setattr(
        saved_models,
        "plot_skill_trajectories",
        lambda *args, **kwargs: titles.append(kwargs["title"]) or plot(*args, **kwargs),
    )
    main(
        [
            str(cheetah_model),
            "--env",
            "sb3_fog/HalfCheetah-v0",
            "--n-skills",
            "4",
            "--video-skills",
            "0",
            "--max-episode-steps",
            "10",
            "--out",
            str(tmp_path),
        ]
    )
    report = json.loads((tmp_path / "metrics.json").read_text())
    method, metrics, machine = titles[0].splitlines()
    assert method == "FoG, 160 steps, sb3_fog/HalfCheetah-v0"
    coverage, flips = int(report["metrics"]["state_coverage"]), report["metrics"]["flip_percentage"]
    assert metrics == f"4 skills, coverage {coverage} cells, flipped {flips:.1f}%"
    assert machine == f"evaluated on {cpu_name()}" and report["settings"]["cpu"] == cpu_name()


def test_the_video_labels_each_skill(cheetah_model, tmp_path, monkeypatch):
    from sb3_fog.applications import saved_models
    from sb3_fog.evaluation.video import record_skill_video

    calls = []
    monkeypatch.setattr(
        saved_models, "record_skill_video", lambda *args, **kwargs: calls.append(kwargs) or record_skill_video(*args, **kwargs)
    )
    main(
        [
            str(cheetah_model),
            "--env",
            "sb3_fog/HalfCheetah-v0",
            "--n-skills",
            "3",
            "--video-skills",
            "2",
            "--video-format",
            "gif",
            "--max-episode-steps",
            "4",
            "--out",
            str(tmp_path),
        ]
    )
    assert calls[0]["labels"] == ["skill 0", "skill 1"] and (tmp_path / "skills.gif").is_file()


def test_a_label_is_drawn_in_the_corner_of_its_tile_only():
    from sb3_fog.evaluation.video import _grid, record_skill_video
    from sb3_fog.skills import make_skill_space

    tiles = [np.full((40, 64, 3), 120, dtype=np.uint8) for _ in range(2)]
    colors = np.array([[1.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]])
    plain, labelled = _grid(tiles, colors), _grid(tiles, colors, ["skill 0", "skill 1"])
    assert plain.shape == labelled.shape
    rows, columns = np.nonzero((plain != labelled).any(axis=2))
    assert rows.min() >= 4 and rows.max() < 4 + 20  # below the 4-pixel colour bar, in the top rows of the tile
    assert {column < 64 for column in columns} == {True, False}  # both tiles carry one
    corner = labelled[4:16, 0:40]
    assert (corner > 200).all(axis=2).any() and (corner == 0).all(axis=2).any()  # light text on a dark box
    with pytest.raises(ValueError, match="a label per recorded skill"):
        record_skill_video(
            None,
            "sb3_fog/HalfCheetah-v0",
            np.eye(4, dtype=np.float32)[:2],
            "x.gif",
            labels=["one"],
            skill_space=make_skill_space(4),
        )


def test_the_committed_models_pickle_only_core_modules():
    """A saved model names the modules of what it pickles (the method, policy, replay buffer, skill space,
    state statistics): all of them the core's, so moving the modules of the evaluation and application
    layers (sb3_fog.evaluation, sb3_fog.applications) leaves every saved file loading as it was."""
    import base64
    import re
    import zipfile
    from pathlib import Path

    models = sorted((Path(__file__).resolve().parents[1] / "models").glob("*/model.zip"))
    assert models
    above_the_core = ("evaluation", "applications", "experiments", "judge", "llm", "__main__")
    for path in models:
        with zipfile.ZipFile(path) as archive:
            data = archive.read("data").decode()
            blobs = [archive.read(name) for name in archive.namelist()]
        blobs += [base64.b64decode(blob) for blob in re.findall(r'":serialized:": "([^"]+)"', data)]
        named = {name.decode() for blob in blobs for name in re.findall(rb"sb3_fog(?:\.\w+)+", blob)}
        assert "sb3_fog.buffers" in named, (path, named)  # it sees the pickled classes' modules
        assert not [name for name in named if name.split(".")[1] in above_the_core], (path, named)
