"""The extras: setup.cfg's install_requires is what METRA / FoG on a state env need, every optional
package is in its extra, and without the extras ``import sb3_fog``, training and the command work
while each feature that needs one raises a one-line error naming it."""

from __future__ import annotations

import configparser
import json
import os
import pickle
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sb3_fog.extras import OPTIONAL, MissingExtra, available, require

ROOT = Path(__file__).resolve().parents[1]
#: The extras that ``all`` gathers (ray and notebooks are tools of their own, not features).
FEATURE_EXTRAS = ("clip", "kitchen", "llm", "report")


def requirements(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines() if line.strip() and not line.strip().startswith("#")]


def distribution(requirement: str) -> str:
    return re.split(r"[\s<>=!~;\[]", requirement, maxsplit=1)[0].lower()


@pytest.fixture(scope="module")
def setup_cfg() -> configparser.ConfigParser:
    parser = configparser.ConfigParser()
    parser.read(ROOT / "setup.cfg")
    return parser


def test_install_requires_has_no_optional_package(setup_cfg):
    required = {distribution(line) for line in requirements(setup_cfg["options"]["install_requires"])}
    optional = {name for name, _ in OPTIONAL.values()}
    assert not required & optional
    # open_clip is the only user of torchvision; torch stays mandatory (and pinned with it in constraints.txt)
    assert "torch" in required and "torchvision" not in required


def test_each_optional_package_is_in_the_extra_its_error_names(setup_cfg):
    extras = setup_cfg["options.extras_require"]
    for module, (name, extra) in OPTIONAL.items():
        assert name in {distribution(line) for line in requirements(extras[extra])}, (module, extra)
    assert "torchvision" in {distribution(line) for line in requirements(extras["clip"])}


def test_all_is_every_feature_extra(setup_cfg):
    extras = setup_cfg["options.extras_require"]
    union = sorted({line for extra in FEATURE_EXTRAS for line in requirements(extras[extra])})
    assert sorted(requirements(extras["all"])) == union


def test_run_sh_installs_every_extra():
    assert re.search(r"^EXTRAS=all,dev$", (ROOT / "run.sh").read_text(), re.MULTILINE)


def test_the_error_names_the_package_and_the_extra():
    assert str(MissingExtra("CLIP scores", "open_clip")) == 'CLIP scores need open-clip-torch: pip install "sb3-fog[clip]"'
    error = MissingExtra("mp4 videos", "imageio_ffmpeg", alternative="or write a .gif")
    assert str(error) == 'mp4 videos need imageio-ffmpeg: pip install "sb3-fog[report]"; or write a .gif'
    assert isinstance(error, ImportError) and error.extra == "report"
    assert str(pickle.loads(pickle.dumps(error))) == str(error)  # e.g. from a sweep's worker process


def test_an_import_error_inside_an_installed_package_is_not_called_a_missing_extra(tmp_path, monkeypatch):
    (tmp_path / "half_installed").mkdir()
    (tmp_path / "half_installed" / "__init__.py").write_text("import no_such_module_of_sb3_fog_tests\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(OPTIONAL, "half_installed", ("half-installed", "clip"))
    with pytest.raises(ModuleNotFoundError) as error:
        require("half_installed", "Tests")
    assert not isinstance(error.value, MissingExtra) and error.value.name == "no_such_module_of_sb3_fog_tests"
    assert require("json", "Tests").__name__ == "json" and available("json") and not available("no_such_module_x")


#: Run in a fresh interpreter in which the optional packages cannot be imported, as after
#: ``pip install sb3-fog`` without extras; prints a JSON object of what each step gave.
WITHOUT_EXTRAS = """
import importlib.abc, json, sys, warnings

BLOCKED = {blocked!r}


class WithoutExtras(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None


sys.meta_path.insert(0, WithoutExtras())
results = {{}}


def error_of(function):
    try:
        function()
    except ImportError as error:
        return f"{{type(error).__name__}}: {{error}}"
    return None


import gymnasium as gym

import sb3_fog
from sb3_fog import FoG, FoGWrapper
from sb3_fog.experiments.cli import main
from sb3_fog.scores import point_north

env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0), phi_net_arch=(16,))
model = FoG("MlpPolicy", env, learning_starts=64, batch_size=16, policy_kwargs={{"net_arch": [16]}}, phi_net_arch=(16,), seed=0)
model.learn(160)
results["learned"] = int(model.num_timesteps)
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    results["train"] = main(["train", {tiny!r}, "--out", {run!r}, "--set", "epochs=1"])
results["train_warnings"] = [str(warning.message) for warning in caught if "TensorBoard" in str(warning.message)]

from pathlib import Path

from sb3_fog.experiments.report import bootstrap_interval
from sb3_fog.llm.client import LLMError, complete
from sb3_fog.llm.worker import Sandbox, _seccomp_hint
from sb3_fog.scores.clip import CLIPScore
from sb3_fog.evaluation.video import open_video_writer

results["clip"] = error_of(lambda: CLIPScore(("a cheetah on its feet", "a cheetah on its back")))
results["kitchen"] = error_of(lambda: gym.make("sb3_fog/Kitchen-v0"))
results["report"] = error_of(lambda: bootstrap_interval([1.0, 2.0, 3.0]))
results["mp4"] = error_of(lambda: open_video_writer(Path({run!r}) / "skills.mp4", fps=30))
try:
    complete("hello", provider="anthropic", api_key="not a key")
except LLMError as error:
    results["llm"] = str(error)
results["seccomp"] = _seccomp_hint(Sandbox(layers=0, landlock_abi=0, uid=0))
results["loaded"] = sorted(name for name in BLOCKED if name in sys.modules)
print(json.dumps(results))
"""


@pytest.fixture(scope="module")
def without_extras(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("without_extras")
    script = WITHOUT_EXTRAS.format(
        blocked=sorted({*OPTIONAL, "torchvision"}),
        tiny=str(ROOT / "configs" / "tiny_point.yaml"),
        run=str(folder / "run"),
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(script)], cwd=folder, env=env,
                            capture_output=True, text=True, timeout=600)  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    return {**json.loads(result.stdout.strip().splitlines()[-1]), "run": folder / "run"}


def test_import_and_training_need_no_extra(without_extras):
    assert without_extras["learned"] >= 160 and without_extras["loaded"] == []
    # sb3-fog train runs too, without TensorBoard's logs, and says which extra writes them
    run = without_extras["run"]
    assert without_extras["train"] == 0 and (run / "model.zip").is_file() and not (run / "tb").exists()
    assert without_extras["train_warnings"] == [
        f'TensorBoard logs need tensorboard: pip install "sb3-fog[report]"; training without {run / "tb"}'
    ]


@pytest.mark.parametrize(("feature", "line"), [
    ("clip", 'MissingExtra: CLIP scores need open-clip-torch: pip install "sb3-fog[clip]"'),
    ("kitchen", 'MissingExtra: The kitchen envs need gymnasium-robotics: pip install "sb3-fog[kitchen]"'),
    ("report", 'MissingExtra: Bootstrap intervals of reports need scipy: pip install "sb3-fog[report]"'),
    ("mp4", 'MissingExtra: mp4 videos need imageio-ffmpeg: pip install "sb3-fog[report]"; or write a .gif'),
    ("llm", 'Requests to anthropic need anthropic: pip install "sb3-fog[llm]"'),
    ("seccomp", '. Seccomp filters need pyseccomp: pip install "sb3-fog[llm]"'),
])  # fmt: skip
def test_a_feature_without_its_extra_says_which_to_install(without_extras, feature, line):
    assert without_extras[feature] == line
