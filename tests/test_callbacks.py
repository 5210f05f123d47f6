import csv
import json

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
import pytest
from conftest import every_state_desirable, tiny_fog
from stable_baselines3.common.logger import Figure, KVWriter, configure

from sb3_fog import FoGWrapper
from sb3_fog.evaluation.callbacks import SkillEvaluationCallback
from sb3_fog.scores import halfcheetah_not_flipped


class Capture(KVWriter):
    """Keeps everything the logger writes, with what each key is excluded from."""

    def __init__(self):
        self.records = []

    def write(self, key_values, key_excluded, step=0):
        self.records.append((step, dict(key_values), dict(key_excluded)))

    def close(self):
        pass


def short_env(env_id, steps=20, **kwargs):
    return FoGWrapper(gym.make(env_id, max_episode_steps=steps), phi_net_arch=(8,), **kwargs)


def csv_rows(folder):
    with open(folder / "progress.csv", newline="") as file:
        return list(csv.DictReader(file))


def train_with(callback, env, folder, steps):
    model = tiny_fog(env)
    logger = configure(str(folder), ["csv"])
    capture = Capture()
    logger.output_formats.append(capture)
    model.set_logger(logger)
    model.learn(steps, callback=callback)
    return model, capture


def test_point_env_logs_metrics_figures_and_jsonl_and_skips_video(tmp_path):
    north = lambda cells: cells[:, 1] > 0  # noqa: E731
    callback = SkillEvaluationCallback(
        short_env("sb3_fog/PointNav-v0", skill_dim=2),
        eval_freq=80,
        n_skills=4,
        log_dir=tmp_path / "evals",
        region=north,
        video_freq=80,
    )
    with pytest.warns(UserWarning, match="cannot render"):
        _, capture = train_with(
            callback, short_env("sb3_fog/PointNav-v0", skill_dim=2, score=every_state_desirable()), tmp_path, 160
        )

    rows = csv_rows(tmp_path)
    evaluated = [row for row in rows if row.get("eval/state_coverage")]
    assert [int(row["time/total_timesteps"]) for row in evaluated] == [80, 160]  # 8 episodes of 20 steps
    for key in ("region_share", "safe_state_coverage", "mean_episode_length", "mean_score"):
        assert evaluated[0][f"eval/{key}"] != ""
    assert float(evaluated[0]["eval/mean_episode_length"]) == 20.0
    assert "eval/flip_percentage" not in rows[0] and "eval/skills" not in rows[0]  # no pitch; figures not in csv

    figures = [
        (values["eval/skills"], excluded["eval/skills"]) for _, values, excluded in capture.records if "eval/skills" in values
    ]
    assert len(figures) == 2 and isinstance(figures[0][0], Figure)
    assert "tensorboard" not in figures[0][1] and {"stdout", "csv", "json", "log"} <= set(figures[0][1])

    folder = tmp_path / "evals"
    assert (folder / "skills_80.png").stat().st_size > 0 and (folder / "skills_160.png").stat().st_size > 0
    lines = [json.loads(line) for line in (folder / "evaluations.jsonl").read_text().splitlines()]
    assert [line["timesteps"] for line in lines] == [80, 160]
    assert {"state_coverage", "region_share", "safe_state_coverage", "mean_score", "mean_episode_length"} <= set(lines[0])
    assert lines[0]["state_coverage"] == float(evaluated[0]["eval/state_coverage"])
    assert not list(folder.glob("*.mp4")) and callback.video_freq == 0  # videos switched off after the warning


def test_halfcheetah_logs_flips_and_writes_a_readable_video(tmp_path):
    callback = SkillEvaluationCallback(
        short_env("sb3_fog/HalfCheetah-v0", skill_dim=4, score=halfcheetah_not_flipped()),
        eval_freq=160,
        n_skills=4,
        log_dir=tmp_path,
        video_freq=160,
        video_skills=2,
    )
    env = short_env("sb3_fog/HalfCheetah-v0", skill_dim=4, score=halfcheetah_not_flipped())
    train_with(callback, env, tmp_path, 160)
    row = [row for row in csv_rows(tmp_path) if row.get("eval/state_coverage")][0]
    assert 0.0 <= float(row["eval/flip_percentage"]) <= 100.0 and 0.0 <= float(row["eval/mean_score"]) <= 1.0
    video = tmp_path / "skills_160.mp4"
    frames = iio.imread(video, plugin="FFMPEG")
    # the start frame and one frame per step; 2 skills side by side, each 160 x 120 under a colour bar
    assert frames.shape[0] == 21 and frames.shape[2] == 320 and frames.shape[1] >= 124
    assert (tmp_path / "skills_160.png").exists()


def test_bad_eval_envs_are_rejected(tmp_path):
    with pytest.raises(TypeError, match="FoGWrapper"):
        SkillEvaluationCallback(gym.make("sb3_fog/PointNav-v0"), log_dir=tmp_path)
    callback = SkillEvaluationCallback(short_env("sb3_fog/PointNav-v0", skill_dim=3), log_dir=tmp_path)
    with pytest.raises(ValueError, match="differ from the model"):
        tiny_fog(short_env("sb3_fog/PointNav-v0", skill_dim=2)).learn(10, callback=callback)


def test_video_of_discrete_skills_in_a_grid_with_every_second_frame(tmp_path):
    from sb3_fog.evaluation.video import record_skill_video
    from sb3_fog.skills import DiscreteSkills

    skills = DiscreteSkills(3)
    path = record_skill_video(
        None,
        "sb3_fog/HalfCheetah-v0",
        skills.evaluation_skills(3, None),
        tmp_path / "grid.mp4",
        skill_space=skills,
        render_kwargs={"width": 64, "height": 48, "max_episode_steps": 10},
        frame_every=2,
    )
    frames = iio.imread(path, plugin="FFMPEG")
    # start + steps 2, 4, ..., 10; 3 tiles in 2 columns and 2 rows, padded to multiples of 16 pixels
    assert frames.shape == (6, 112, 128, 3)
    with pytest.raises(ValueError, match="must end in"):
        record_skill_video(
            None, "sb3_fog/HalfCheetah-v0", skills.evaluation_skills(1, None), tmp_path / "x.avi", skill_space=skills
        )


class ObservationRecorder:
    """A stand-in policy that records what it is fed (and acts with zeros), with FoG's attributes."""

    def __init__(self, skill_space, state_normalization):
        self.skill_space, self.state_normalization, self.seen = skill_space, state_normalization, []

    def predict(self, observation, deterministic=True):
        self.seen.append(np.array(observation))
        return np.zeros(6, dtype=np.float32), None


def test_a_video_feeds_the_policy_the_states_its_evaluation_feeds_it(tmp_path):
    """A model trained on normalised states sees them normalised in its videos too (it saw raw
    states there once, and its videos showed other behaviour than its evaluation)."""
    from sb3_fog.envs.statistics import preset_statistics
    from sb3_fog.evaluation.video import record_skill_video
    from sb3_fog.skills import make_skill_space

    skills = make_skill_space(2)
    statistics = preset_statistics("sb3_fog/HalfCheetah-v0")
    skill = skills.evaluation_skills(1, np.random.default_rng(0))
    expected, _ = FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0"), skills=skills, state_normalization=statistics).reset(seed=0)
    render = {"width": 32, "height": 32, "max_episode_steps": 3}
    for explicit in ("model", statistics):
        policy = ObservationRecorder(skills, statistics)
        record_skill_video(
            policy, "sb3_fog/HalfCheetah-v0", skill, tmp_path / "v.gif", render_kwargs=render, state_normalization=explicit
        )
        np.testing.assert_allclose(policy.seen[0][:18], expected[:18], rtol=1e-6)
    raw = ObservationRecorder(skills, statistics)
    record_skill_video(
        raw, "sb3_fog/HalfCheetah-v0", skill, tmp_path / "v.gif", render_kwargs=render, state_normalization=None
    )
    assert not np.allclose(raw.seen[0][:18], expected[:18])
    with pytest.raises(ValueError, match="state_normalization must be"):
        record_skill_video(raw, "sb3_fog/HalfCheetah-v0", skill, tmp_path / "v.gif", state_normalization="preset")
