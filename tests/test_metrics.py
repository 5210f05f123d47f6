import numpy as np
import pytest

from sb3_fog.evaluation.metrics import (
    flip_percentage,
    max_abs_pitches,
    region_coverage,
    region_share,
    region_state_share,
    safe_state_coverage,
    state_coverage,
    upside_down_percentage,
)


def test_coverage_counts_distinct_cells_across_trajectories():
    a = np.array([[0.1, 0.1], [0.9, 0.2], [1.5, 0.5], [1.6, -0.5]])  # cells (0,0) (0,0) (1,0) (1,-1)
    b = np.array([[0.2, 0.3], [-0.5, 0.3]])  # (0,0) again, (-1,0)
    assert state_coverage([a, b]) == 4
    # 1-D positions (HalfCheetah x): floor(x)
    assert state_coverage([np.array([0.0, 0.5, 1.2, 2.9, -0.1])]) == 4
    # the final next state counts
    assert state_coverage([np.array([[0.0], [5.5]])]) == 2


def test_region_metrics_use_cell_centres():
    north = lambda cells: cells[:, 1] > 0  # noqa: E731
    trajectory = np.array([[0.5, 0.5], [0.5, 1.5], [0.5, -0.5], [0.5, -1.5]])
    assert region_coverage([trajectory], north) == 2
    assert region_share([trajectory], north) == pytest.approx(0.5)
    # a cell straddling nothing: floor(-0.2) = -1 -> centre -0.5 is south
    assert region_share([np.array([[0.0, -0.2]])], north) == 0.0
    assert safe_state_coverage([trajectory, np.array([[3.5, 3.5]])], north) == 3 - 2
    assert region_share([], north) == 0.0


def test_full_roll_counts_once_as_a_flip_and_upright_does_not():
    upright = np.linspace(-0.5, 0.5, 200)
    full_roll = np.linspace(0.0, 2 * np.pi, 200)  # ends upright at 2 pi, upside down on the way
    rolled_back_upright = np.full(200, 2 * np.pi)  # raw angle 2 pi but upright: not a flip
    assert flip_percentage([upright]) == 0.0
    assert flip_percentage([full_roll]) == 100.0
    assert flip_percentage([rolled_back_upright]) == 0.0
    assert flip_percentage([upright, full_roll, upright, rolled_back_upright]) == 25.0
    with pytest.raises(ValueError):
        flip_percentage([])


def test_upside_down_share_counts_states_and_max_pitch_is_unwrapped():
    upright = np.zeros(5)
    rolled = np.array([0.0, 1.0, 3.0, 5.0, 2 * np.pi])  # cos < 0 at 3.0 only
    assert upside_down_percentage([upright, rolled]) == pytest.approx(10.0)
    assert upside_down_percentage([upright]) == 0.0 and flip_percentage([upright, rolled]) == 50.0
    assert max_abs_pitches([upright, rolled, -rolled]) == pytest.approx([0.0, 2 * np.pi, 2 * np.pi])
    with pytest.raises(ValueError):
        upside_down_percentage([])


def test_region_state_share_weighs_time_not_cells():
    # one trajectory that sits north for 9 steps and dips south once: 1 cell of 2 but 9 states of 10
    positions = [np.array([[0.5, 0.5]] * 9 + [[0.5, -0.5]])]
    north = lambda points: points[:, 1] > 0  # noqa: E731
    assert region_share(positions, north) == 0.5
    assert region_state_share(positions, north) == pytest.approx(0.9)
    assert region_state_share([], north) == 0.0
