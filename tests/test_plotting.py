import gymnasium as gym
import imageio.v3 as iio
import matplotlib
import numpy as np
import pytest

from sb3_fog import FoGWrapper, evaluate_skills
from sb3_fog.envs import LAYOUTS, StateLayout
from sb3_fog.evaluation import SkillEvaluation, SkillTrajectory
from sb3_fog.evaluation.plotting import is_one_hot, plot_skill_trajectories, skill_colors

POINT = LAYOUTS["sb3_fog/PointNav-v0"]
CHEETAH = LAYOUTS["sb3_fog/HalfCheetah-v0"]


class GoAlongSkill:
    def predict(self, obs, deterministic=True):
        return obs[2:4].astype(np.float32), None


def cheetah_evaluation(pitch_turns):
    """HalfCheetah-like rollouts: x moves with the skill; the pitch turns by ``pitch_turns[i]`` full turns."""
    skills = np.eye(4)[np.arange(len(pitch_turns)) % 4]
    trajectories = []
    for skill, turns in zip(skills, pitch_turns, strict=True):
        states = np.zeros((21, 18))
        states[:, 0] = np.linspace(0.0, 10.0 * (np.argmax(skill) - 1.5), 21)
        states[:, 2] = np.linspace(0.0, 2 * np.pi * turns, 21)
        trajectories.append(SkillTrajectory(skill, states, np.ones(20), np.zeros(20)))
    return SkillEvaluation(trajectories, 10, 0.0, None, 1.0, 20.0)


def test_xy_plot_has_one_line_per_skill_coloured_by_direction(tmp_path):
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
    evaluation = evaluate_skills(GoAlongSkill(), env, n_skills=6, region=lambda c: c[:, 1] > 0)
    backend = matplotlib.get_backend()
    figure = plot_skill_trajectories(evaluation, POINT, path=tmp_path / "skills.png")
    lines = figure.axes[0].get_lines()
    assert len(lines) == 6
    expected = skill_colors(np.stack([t.skill for t in evaluation.trajectories]))
    np.testing.assert_allclose([matplotlib.colors.to_rgba(line.get_color()) for line in lines], expected)
    assert "coverage" in figure.axes[0].get_title() and "region" in figure.axes[0].get_title()
    image = iio.imread(tmp_path / "skills.png")
    assert image.ndim == 3 and image.shape[0] > 100
    assert matplotlib.get_backend() == backend  # no global backend switch


def test_continuous_colours_follow_the_direction_and_discrete_the_index():
    directions = np.array([[1.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    colors = skill_colors(directions)
    assert np.allclose(colors[0], colors[1]) and not np.allclose(colors[0], colors[2])
    one_hots = np.eye(3)[[0, 1, 0, 2]]
    assert is_one_hot(one_hots) and not is_one_hot(directions)
    colors = skill_colors(one_hots)
    assert np.allclose(colors[0], colors[2]) and len({tuple(c) for c in colors}) == 3
    # 20 discrete skills still get 20 distinct colours
    assert len({tuple(c) for c in skill_colors(np.eye(20))}) == 20


def test_x_over_skill_plot_marks_flips_only_when_there_are_any(tmp_path):
    flipping = plot_skill_trajectories(cheetah_evaluation([0.0, 1.0, 0.0, 0.0]), CHEETAH, path=tmp_path / "x.png")
    axis = flipping.axes[0]
    assert len(axis.get_lines()) == 4 + 1  # 4 rollouts and the x = 0 line
    assert axis.get_xlabel() == "x" and axis.get_legend() is not None
    assert (tmp_path / "x.png").stat().st_size > 0
    upright = plot_skill_trajectories(cheetah_evaluation([0.0, 0.1, 0.0, 0.0]), CHEETAH, title="upright")
    assert upright.axes[0].get_legend() is None and upright.axes[0].get_title() == "upright"


def test_bad_input_is_reported():
    evaluation = cheetah_evaluation([0.0])
    with pytest.raises(ValueError, match="1-D or 2-D"):
        plot_skill_trajectories(evaluation, StateLayout(position_dims=(0, 1, 2)))
    with pytest.raises(ValueError, match="no trajectories"):
        plot_skill_trajectories(SkillEvaluation([], 0, None, None, 1.0, 0.0), POINT)
