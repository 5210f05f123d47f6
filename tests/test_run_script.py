"""run.sh installs only when setup.cfg / constraints.txt / pyproject.toml changed since the venv's last install."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

FAKE_PYTHON = """#!/bin/sh
# Stands in for the venv's python: logs pip installs, imports succeed.
if [ "$1" = "-m" ] && [ "$2" = "pip" ]; then echo install >> "{log}"; fi
exit 0
"""


@pytest.fixture
def project(tmp_path: Path) -> Path:
    shutil.which("bash") or pytest.skip("needs bash")
    for name in ("run.sh", "setup.cfg", "constraints.txt", "pyproject.toml"):
        shutil.copy(ROOT / name, tmp_path / name)
    venv = tmp_path / "venv" / "bin"
    venv.mkdir(parents=True)
    (venv / "python").write_text(FAKE_PYTHON.format(log=tmp_path / "installs.log"))
    (venv / "python").chmod(0o755)
    return tmp_path


def setup(project: Path) -> str:
    env = {**os.environ, "VENV": str(project / "venv"), "PYTHON": sys.executable}
    result = subprocess.run(["bash", "run.sh", "setup"], cwd=project, env=env, capture_output=True, text=True, check=True)
    return result.stdout


def installs(project: Path) -> int:
    log = project / "installs.log"
    return len(log.read_text().split()) if log.exists() else 0


def test_second_setup_skips_the_install_and_says_so(project):
    assert "installing the project" in setup(project) and installs(project) == 1
    assert "up to date" in setup(project) and installs(project) == 1


def test_a_changed_constraints_file_installs_again(project):
    setup(project)
    with open(project / "constraints.txt", "a") as constraints:
        constraints.write("# changed\n")
    assert "installing the project" in setup(project) and installs(project) == 2


def test_a_failed_install_leaves_no_stamp(project):
    (project / "venv" / "bin" / "python").write_text("#!/bin/sh\n[ \"$2\" = pip ] && exit 1\nexit 0\n")
    env = {**os.environ, "VENV": str(project / "venv"), "PYTHON": sys.executable}
    result = subprocess.run(["bash", "run.sh", "setup"], cwd=project, env=env, capture_output=True, text=True)
    assert result.returncode != 0 and not (project / "venv" / ".sb3_fog-install-stamp").exists()


FAKE_PYTHON_WITH_ARGS = """#!/bin/sh
# Stands in for the venv's python: logs what pip is asked to install, imports succeed.
if [ "$1" = "-m" ] && [ "$2" = "pip" ]; then echo "$@" >> "{log}"; fi
exit 0
"""
FAKE_JUPYTER = """#!/bin/sh
echo "$@" > "{log}"
"""


@pytest.fixture
def notebook_project(project: Path) -> Path:
    bin_dir = project / "venv" / "bin"
    (bin_dir / "python").write_text(FAKE_PYTHON_WITH_ARGS.format(log=project / "pip.log"))
    (bin_dir / "jupyter").write_text(FAKE_JUPYTER.format(log=project / "jupyter.log"))
    (bin_dir / "jupyter").chmod(0o755)
    return project


def run_job(project: Path, *job: str) -> str:
    env = {**os.environ, "VENV": str(project / "venv"), "PYTHON": sys.executable}
    return subprocess.run(["bash", "run.sh", *job], cwd=project, env=env, capture_output=True, text=True, check=True).stdout


def pip_installs(project: Path) -> list[str]:
    log = project / "pip.log"
    return [line.split()[-1] for line in log.read_text().splitlines()] if log.exists() else []


def test_notebooks_installs_the_extra_then_opens_jupyterlab(notebook_project):
    run_job(notebook_project, "notebooks", "--no-browser")
    assert pip_installs(notebook_project) == [".[all,dev,notebooks]"]
    assert (notebook_project / "jupyter.log").read_text().split() == ["lab", "notebooks/", "--no-browser"]
    # the venv has every extra the other jobs need: no second install
    assert "up to date" in run_job(notebook_project, "setup") and len(pip_installs(notebook_project)) == 1
    assert "up to date" in run_job(notebook_project, "notebooks") and len(pip_installs(notebook_project)) == 1


def test_notebooks_after_a_setup_adds_the_extra(notebook_project):
    run_job(notebook_project, "setup")
    assert "up to date" in run_job(notebook_project, "setup")
    run_job(notebook_project, "notebooks")
    assert pip_installs(notebook_project) == [".[all,dev]", ".[all,dev,notebooks]"]


def test_a_stamp_without_the_extras_line_is_dev_and_setup_adds_every_feature(notebook_project):
    run_job(notebook_project, "setup")
    stamp = notebook_project / "venv" / ".sb3_fog-install-stamp"
    stamp.write_text(stamp.read_text().splitlines()[0] + "\n")  # a stamp of before the extras line: dev
    run_job(notebook_project, "setup")
    assert pip_installs(notebook_project) == [".[all,dev]", ".[dev,all]"]
    assert "up to date" in run_job(notebook_project, "setup")


def test_the_notebooks_extra_brings_jupyter():
    import configparser

    setup = configparser.ConfigParser()
    setup.read(ROOT / "setup.cfg")
    extra = setup["options.extras_require"]["notebooks"].split()
    assert any(requirement.startswith("jupyterlab") for requirement in extra)
    assert any(requirement.startswith("ipykernel") for requirement in extra)
