"""One registry of what the package offers by name: methods and ready scores (regions: :mod:`sb3_fog.evaluation.metrics`).

:data:`METHODS` is the one table of methods: the experiment configs (``method:``), the evaluation
CLI (``--algo``) and the loader of saved files (:func:`sb3_fog.applications.saved_models.load_model`) all read
it, so a name means the same thing everywhere. :mod:`sb3_fog.experiments.registry` adds the
config-only scores on top.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_fog.csf import CSF, GuidedCSF
from sb3_fog.dads import DADS, GuidedDADS
from sb3_fog.diayn import DIAYN, GuidedDIAYN
from sb3_fog.dodont import DoDont
from sb3_fog.fog import FoG
from sb3_fog.fr_sac import FRSAC
from sb3_fog.lsd import LSD, GuidedLSD
from sb3_fog.metra import METRA
from sb3_fog.scores import Score, ant_north, halfcheetah_front_tip_upright, halfcheetah_not_flipped, point_north


@dataclass(frozen=True)
class MethodSpec:
    """A method: the class that trains it, the env it trains on, and whether it needs a score.

    :param name: the name configs (``method:``) and ``sb3-fog eval --algo`` know it by.
    :param algorithm: the class that trains it and loads its saved files. Several methods may share
        one (METRA+ is :class:`sb3_fog.FoG` with a hand-written score): what tells them apart is the
        score, not the class.
    :param learns_skills: it trains on :class:`sb3_fog.FoGWrapper` envs (skills in the observation,
        a phi); ``False``: one skill-free policy on :class:`sb3_fog.wrappers.ScoreReward` (FR-SAC).
    :param needs_score: why the method cannot run without a score (the text a config missing one is
        told); ``None``: it runs without one.
    :param configurable: a config may name it; ``False`` for a class that is only loaded (stock SAC).

    A method's defaults are its class's constructor defaults: configs, their validation and the
    memory estimate read them from the signature, so they are not repeated here.
    """

    name: str
    algorithm: type[BaseAlgorithm]
    learns_skills: bool = True
    needs_score: str | None = None
    configurable: bool = True

    @property
    def saved_class(self) -> str:
        """The class name saved files record (``algorithm_name`` in the zip's ``data``)."""
        return self.algorithm.__name__


def _by_name(*specs: MethodSpec) -> dict[str, MethodSpec]:
    table = {spec.name: spec for spec in specs}
    if len(table) != len(specs):
        raise ValueError("two methods share a name")
    return table


#: Every method, by name: the one table the configs, their validation, the builders, the runner,
#: the gallery, the evaluation CLI and the loader of saved files read. To add a method, add its
#: record here (or, from your own code, ``METHODS[spec.name] = spec`` before a config names it);
#: nothing else needs to change. A new class should record its name at save time, as
#: :class:`sb3_fog.METRA` does (``self.algorithm_name = type(self).__name__``, which subclasses
#: inherit): a file loads with the class it records, as the first record of that class
#: (:func:`method_of_class`). A guided method (a score re-weights its reward) says why it needs the
#: score in ``needs_score``, and should mix in :class:`sb3_fog.fog.fog.ScoreGuidance`, which refuses
#: steps without one.
METHODS: dict[str, MethodSpec] = _by_name(
    MethodSpec(
        "fog",
        FoG,
        needs_score="FoG multiplies METRA's reward by the score f(s') of the reached state (e.g. "
        "halfcheetah_front_tip_upright, clip); without one it would train METRA (method: metra)",
    ),
    MethodSpec("metra", METRA),
    MethodSpec(
        "metra_plus",
        FoG,
        needs_score="METRA+ multiplies METRA's reward by a hand-written reward in [0, 1] (e.g. halfcheetah_run_minus_flip)",
    ),
    MethodSpec("lsd", LSD),
    MethodSpec(
        "guided_lsd",
        GuidedLSD,
        needs_score="guided LSD multiplies LSD's reward by the score f(s') (e.g. point_north)",
    ),
    MethodSpec("diayn", DIAYN),
    MethodSpec(
        "guided_diayn",
        GuidedDIAYN,
        needs_score="guided DIAYN multiplies DIAYN's reward by the score f(s') (e.g. point_north)",
    ),
    MethodSpec("dads", DADS),
    MethodSpec(
        "guided_dads",
        GuidedDADS,
        needs_score="guided DADS multiplies DADS's reward by the score f(s') (e.g. point_north)",
    ),
    MethodSpec("csf", CSF),
    MethodSpec(
        "guided_csf",
        GuidedCSF,
        needs_score="guided CSF multiplies CSF's reward by the score f(s') (e.g. point_north)",
    ),
    MethodSpec(
        "dodont",
        DoDont,
        needs_score="DoDont multiplies METRA's reward by its instruction network (score dodont_instruction)",
    ),
    # DoDont's class with a network trained on demonstrations relabelled by a foundation-model score,
    # named apart so that sweeps and reports keep the two methods apart
    MethodSpec(
        "dodont_plus",
        DoDont,
        needs_score="DoDont+ multiplies METRA's reward by an instruction network trained on relabelled "
        "demonstrations (score dodont_instruction; sb3-fog dodont train --relabel-...)",
    ),
    MethodSpec("fr_sac", FRSAC, learns_skills=False, needs_score="FR-SAC is SAC rewarded with the score"),
    # stock SB3 SAC on a FoGWrapper (the README's PhiTrainingCallback setup): loaded, not configured
    MethodSpec("sac", SAC, configurable=False),
)


def method_spec(name: str) -> MethodSpec:
    """The record of the method ``name``.

    :param name: a :data:`METHODS` name.
    :raises ValueError: an unknown name (the message lists the known ones).
    """
    spec = METHODS.get(name) if isinstance(name, str) else None
    if spec is None:
        raise ValueError(f"unknown method {name!r}; choose one of {', '.join(method_names())}")
    return spec


def method_names(configurable: bool = False) -> list[str]:
    """The names of :data:`METHODS`, sorted (``configurable``: only those a config may name)."""
    return sorted(name for name, spec in METHODS.items() if spec.configurable or not configurable)


def method_of_class(class_name: str) -> MethodSpec | None:
    """The first :data:`METHODS` record whose class is named ``class_name`` (``None``: none is)."""
    return next((spec for spec in METHODS.values() if spec.saved_class == class_name), None)


#: The ready state scores: name -> factory (keyword ``alpha``, 0 by default).
READY_SCORES: dict[str, Callable[..., Score]] = {
    # the paper's LLM-written function: |front-tip angle| <= 1.57 (a roll stays undesirable)
    "halfcheetah_front_tip_upright": halfcheetah_front_tip_upright,
    # its cosine variant: cos(pitch) >= 0 (a full roll gets the reward back)
    "halfcheetah_not_flipped": halfcheetah_not_flipped,
    "ant_north": ant_north,
    "point_north": point_north,
}
