"""The optional dependencies of sb3_fog, each installed by an extra, and the one-line error of a missing one.

``pip install sb3-fog`` brings what METRA and FoG need on a state MuJoCo env. A feature that needs
more imports its package through :func:`require` where it runs, never at the top of a module, so
that ``import sb3_fog`` and training work without the extras; without the package the feature
raises :class:`MissingExtra`, one line naming the extra::

    >>> from sb3_fog.extras import MissingExtra, require
    >>> str(MissingExtra("CLIP scores", "open_clip"))
    'CLIP scores need open-clip-torch: pip install "sb3-fog[clip]"'

``./run.sh`` installs every extra (``all`` and ``dev``).
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

#: An optional module's top-level name -> (the distribution that provides it, the extra that installs it).
#: Each extra of setup.cfg lists these distributions (tests/test_extras.py checks that it does).
OPTIONAL: dict[str, tuple[str, str]] = {
    "open_clip": ("open-clip-torch", "clip"),
    "gymnasium_robotics": ("gymnasium-robotics", "kitchen"),
    "anthropic": ("anthropic", "llm"),
    "openai": ("openai", "llm"),
    "pyseccomp": ("pyseccomp", "llm"),
    "scipy": ("scipy", "report"),
    "tensorboard": ("tensorboard", "report"),
    "imageio_ffmpeg": ("imageio-ffmpeg", "report"),
    "ray": ("ray", "ray"),
}


class MissingExtra(ImportError):
    """A feature's optional package is not installed; the message names the extra that installs it.

    :param feature: what needs the package, a plural that starts the sentence (``"CLIP scores"``).
    :param module: the package's top-level module, a key of :data:`OPTIONAL`.
    :param alternative: what works without it, appended after a semicolon (``"or write a .gif"``).
    """

    def __init__(self, feature: str, module: str, alternative: str = "") -> None:
        distribution, extra = OPTIONAL[module.split(".")[0]]
        self.feature, self.module, self.alternative = feature, module, alternative
        self.extra, self.distribution = extra, distribution
        message = f'{feature} need {distribution}: pip install "sb3-fog[{extra}]"'
        super().__init__(message + (f"; {alternative}" if alternative else ""), name=module)

    def __reduce__(self) -> tuple[type[MissingExtra], tuple[str, str, str]]:
        # rebuilt from its own arguments (not the message) where a process pool sends it back
        return type(self), (self.feature, self.module, self.alternative)


def require(module: str, feature: str, alternative: str = "") -> ModuleType:
    """Import ``module`` (a package of :data:`OPTIONAL` or one of its submodules) for ``feature``.

    Example::

        open_clip = require("open_clip", "CLIP scores")

    :param module: the dotted module name, e.g. ``"gymnasium_robotics.envs.franka_kitchen.kitchen_env"``.
    :param feature: what needs it, a plural that starts the error's sentence.
    :param alternative: what works without it (see :class:`MissingExtra`).
    :return: the imported module.
    :raises MissingExtra: the package is not installed. An import error from inside an installed
        package (one of its own dependencies is missing) propagates as it is.
    """
    top = module.split(".")[0]
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as error:
        if error.name is None or error.name.split(".")[0] != top:
            raise
        raise MissingExtra(feature, module, alternative) from error


def available(module: str) -> bool:
    """Whether the optional package ``module`` can be imported (found on the path; nothing is imported)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a finder that refuses it, or a module without a spec
        return False
