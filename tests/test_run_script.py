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
