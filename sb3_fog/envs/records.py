"""One record per env id: where the metrics find its position and pitch, and its preset state statistics.

:data:`ENV_RECORDS` is the one table of what sb3_fog knows of an env id beyond Gymnasium's registry:

- its :class:`~sb3_fog.envs.layout.StateLayout` (position and pitch dims, for the metrics; read by
  :func:`sb3_fog.envs.layout_of`, the evaluation and the ready scores);
- its preset :class:`~sb3_fog.envs.layout.StateStatistics`: METRA feeds the policy, the critics and
  phi ``(s - mean) / std`` with statistics fixed before training (its "preset" normaliser), taken
  from random-action rollouts. Ours were computed with
  :func:`~sb3_fog.envs.statistics.compute_state_statistics` (10,000 random rollouts of 50 steps
  each, no early termination, seed 0)::

      python -m sb3_fog.envs.statistics sb3_fog/HalfCheetah-v0 sb3_fog/Ant-v0

  Scores and metrics never see these: they read the raw state in ``info["state"]``;
- the Gymnasium MuJoCo body whose whole state an observation is, where that is so (for
  :func:`~sb3_fog.envs.coordinates.state_coordinates_of`).

An env of your own gets a record the same way (``ENV_RECORDS["own/Walker-v0"] = EnvRecord(layout=...,
statistics=...)``, e.g. in the module that registers it), or from a config's ``env.layout``
(:func:`sb3_fog.experiments.env_section.prepare_env`). :data:`sb3_fog.envs.LAYOUTS` and
:data:`sb3_fog.envs.statistics.STATE_STATISTICS` are read-only views of this table.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from sb3_fog.envs.kitchen import KITCHEN_LAYOUTS
from sb3_fog.envs.layout import StateLayout, StateStatistics
from sb3_fog.envs.pixel import HALFCHEETAH_FRAMES_ID, PIXEL_LAYOUTS

HALFCHEETAH_ID = "sb3_fog/HalfCheetah-v0"
ANT_ID = "sb3_fog/Ant-v0"
POINT_ID = "sb3_fog/PointNav-v0"
PIXEL_POINT_ID = "sb3_fog/PixelPointNav-v0"
PIXEL_POINT_FLOOR_ID = "sb3_fog/PixelPointFloor-v0"


@dataclass(frozen=True)
class EnvRecord:
    """What sb3_fog knows of an env id's state.

    :param layout: where the metrics find position and pitch (``None``: unknown; a config must give
        ``env.layout``).
    :param statistics: the preset state statistics (``state_normalization="preset"``); ``None``: none.
    :param full_state_of: the Gymnasium MuJoCo body (``"half_cheetah"``, ``"ant"``) whose whole state
        ``[qpos, qvel]`` the observation is, so that its coordinates are Gymnasium's with positions;
        ``None`` for any other observation.
    """

    layout: StateLayout | None = None
    statistics: StateStatistics | None = None
    full_state_of: str | None = None


#: Statistics of HalfCheetah-v0's 18-dim state (HalfCheetahFrames-v0 has the same body and state).
_HALFCHEETAH_STATISTICS = StateStatistics(
    mean=(-0.0670323, -0.0865764, 0.0922945, 0.00936196, 0.0283266, -0.00816951, 0.0127992, -0.0562473, -0.0483318, -0.0668259, -0.0509105, 0.0470014, 0.0239111, -0.0492569, 0.0302808, 0.00883365, 0.0106658, -0.00894778),
    std=(0.405932, 0.0763527, 0.247846, 0.25057, 0.270252, 0.262347, 0.321702, 0.291813, 0.277742, 0.735417, 0.775692, 1.58038, 5.51831, 6.67654, 6.83573, 6.27113, 6.43063, 5.9447),
)
_ANT_STATISTICS = StateStatistics(
    mean=(-0.000746441, 0.00561537, 0.712546, 0.83879, 0.000168091, -0.00245925, 0.00193577, 0.00021574, 0.857371, 0.000149219, -0.858708, -0.000539069, -0.857354, 0.00102852, 0.857768, 0.000979543, 0.00100167, -0.0214121, -0.000881251, -0.00502848, 2.85093e-05, -0.000903797, 0.272675, 0.000464674, -0.271933, -0.000940137, -0.2714, 0.000396003, 0.272258),
    std=(0.63942, 0.634101, 0.172382, 0.293053, 0.205694, 0.206823, 0.354513, 0.402419, 0.310931, 0.402709, 0.310716, 0.40255, 0.310548, 0.402445, 0.310619, 0.820851, 0.821008, 0.98089, 1.74253, 1.74849, 1.85933, 4.50808, 4.37603, 4.50468, 4.37162, 4.50743, 4.36931, 4.51608, 4.36707),
)

#: Env id -> its record: sb3_fog's own ids, then any an env module or a config adds.
ENV_RECORDS: dict[str, EnvRecord] = {
    HALFCHEETAH_ID: EnvRecord(StateLayout(position_dims=(0,), pitch_dim=2), _HALFCHEETAH_STATISTICS),
    ANT_ID: EnvRecord(StateLayout(position_dims=(0, 1)), _ANT_STATISTICS),
    POINT_ID: EnvRecord(StateLayout(position_dims=(0, 1))),
    PIXEL_POINT_ID: EnvRecord(StateLayout(position_dims=(0, 1), state_key="true_state")),
    PIXEL_POINT_FLOOR_ID: EnvRecord(StateLayout(position_dims=(0, 1), state_key="true_state")),
    **{env_id: EnvRecord(layout) for env_id, layout in PIXEL_LAYOUTS.items() if env_id != HALFCHEETAH_FRAMES_ID},
    # the observation is HalfCheetah's whole state (the frames ride in info): its statistics and coordinates
    HALFCHEETAH_FRAMES_ID: EnvRecord(PIXEL_LAYOUTS[HALFCHEETAH_FRAMES_ID], _HALFCHEETAH_STATISTICS, "half_cheetah"),
    **{env_id: EnvRecord(layout) for env_id, layout in KITCHEN_LAYOUTS.items()},
}


def env_layout(env_id: str | None) -> StateLayout:
    """The layout of ``env_id``'s record.

    :raises KeyError: no record of the id has a layout (the message names the ids that have one).
    """
    record = ENV_RECORDS.get(env_id) if env_id is not None else None
    if record is None or record.layout is None:
        raise KeyError(
            f"no state layout is known for env id {env_id!r}; pass layout=StateLayout(position_dims=...) "
            f"explicitly (known ids: {sorted(LAYOUTS)})"
        )
    return record.layout


def preset_statistics(env_id: str | None) -> StateStatistics:
    """The preset statistics of ``env_id``'s record.

    :raises KeyError: no record of the id has statistics (the message names the ids that have them).
    """
    record = ENV_RECORDS.get(env_id) if env_id is not None else None
    if record is None or record.statistics is None:
        raise KeyError(
            f"no preset state statistics for env id {env_id!r} (known: {sorted(STATE_STATISTICS)}); pass "
            "StateStatistics(mean, std) yourself, e.g. from compute_state_statistics(env_id)"
        )
    return record.statistics


class RecordField(Mapping[str, Any]):
    """A read-only view of one field of :data:`ENV_RECORDS`: env id -> that field, for the ids whose
    record has it (a value that is not ``None``).

    :param field: the :class:`EnvRecord` field.
    :param name: the view's name, for the error a write gets.
    """

    def __init__(self, field: str, name: str) -> None:
        self.field = field
        self.name = name

    def __getitem__(self, env_id: str) -> Any:
        record = ENV_RECORDS.get(env_id)
        value = getattr(record, self.field) if record is not None else None
        if value is None:
            raise KeyError(env_id)
        return value

    def __iter__(self) -> Iterator[str]:
        return (env_id for env_id, record in list(ENV_RECORDS.items()) if getattr(record, self.field) is not None)

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def __setitem__(self, env_id: str, value: Any) -> None:
        raise TypeError(
            f"{self.name} is a read-only view of sb3_fog.envs.ENV_RECORDS: set "
            f"ENV_RECORDS[{env_id!r}] = EnvRecord({self.field}=...) instead"
        )

    def __repr__(self) -> str:
        return f"{self.name}({dict(self)!r})"


#: Env id -> :class:`StateLayout`, for the ids whose record has one.
LAYOUTS = RecordField("layout", "LAYOUTS")
#: Env id -> preset :class:`StateStatistics`, for the ids whose record has them.
STATE_STATISTICS = RecordField("statistics", "STATE_STATISTICS")
