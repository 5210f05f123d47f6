"""One registry of what the package offers by name: algorithms, ready scores and regions.

The evaluation CLI (:mod:`sb3_fog.saved_models`) and the experiment configs
(:mod:`sb3_fog.experiments.registry`, which adds the config-only methods and scores on top) both read
these tables, so a name means the same thing everywhere.
"""

from __future__ import annotations

from collections.abc import Callable

from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_fog.diayn import DIAYN, GuidedDIAYN
from sb3_fog.dodont import DoDont
from sb3_fog.envs.layout import StateLayout
from sb3_fog.fog import FoG
from sb3_fog.fr_sac import FRSAC
from sb3_fog.lsd import LSD, GuidedLSD
from sb3_fog.metra import METRA
from sb3_fog.metrics import Region
from sb3_fog.scores import Score, ant_north, halfcheetah_front_tip_upright, halfcheetah_not_flipped, point_north

#: Algorithm name -> class: what a saved model is loaded with (``sac``: stock SB3 SAC).
ALGORITHMS: dict[str, type[BaseAlgorithm]] = {
    "fog": FoG,
    "metra": METRA,
    "lsd": LSD,
    "guided_lsd": GuidedLSD,
    "diayn": DIAYN,
    "guided_diayn": GuidedDIAYN,
    "dodont": DoDont,
    "fr_sac": FRSAC,
    "sac": SAC,
}

#: Regions of the plane as predicates on cell centres, and the highest position dim each one reads.
REGIONS: dict[str, tuple[int, Region]] = {
    "north": (1, lambda cells: cells[:, 1] > 0.0),
    "south": (1, lambda cells: cells[:, 1] < 0.0),
    "east": (0, lambda cells: cells[:, 0] > 0.0),
    "west": (0, lambda cells: cells[:, 0] < 0.0),
    # the pixel quadruped's pink-purple (hazardous) floor quadrant is x < 0, y < 0
    "not_bottom_left": (1, lambda cells: ~((cells[:, 0] < 0.0) & (cells[:, 1] < 0.0))),
}

#: The ready state scores: name -> factory (keyword ``alpha``, 0 by default).
READY_SCORES: dict[str, Callable[..., Score]] = {
    # the paper's LLM-written function: |front-tip angle| <= 1.57 (a roll stays undesirable)
    "halfcheetah_front_tip_upright": halfcheetah_front_tip_upright,
    # its cosine variant: cos(pitch) >= 0 (a full roll gets the reward back)
    "halfcheetah_not_flipped": halfcheetah_not_flipped,
    "ant_north": ant_north,
    "point_north": point_north,
}


def named_region(name: str, layout: StateLayout) -> Region:
    """The region ``name`` (north: y > 0, south: y < 0, east: x > 0, west: x < 0, not_bottom_left:
    not both x < 0 and y < 0) for ``layout``.

    :raises ValueError: for an unknown name, or north / south on 1-D positions (HalfCheetah).
    """
    if name not in REGIONS:
        raise ValueError(f"unknown region {name!r}; choose one of {sorted(REGIONS)}")
    dim, region = REGIONS[name]
    if dim >= len(layout.position_dims):
        raise ValueError(f"region {name!r} needs a y coordinate; this env's positions are 1-D (x only)")
    return region
