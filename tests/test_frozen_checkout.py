"""benchmarks/frozen_checkout.sh: the long-run drivers train only from an unchanged worktree at their commit."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "frozen_checkout.sh"


@pytest.fixture(scope="module")
def repository(tmp_path_factory) -> Path:
    """A local clone of this repository (the test never touches the project's own worktree list)."""
    if not shutil.which("bash") or not shutil.which("git") or not (ROOT / ".git").exists():
        pytest.skip("needs bash, git and a git checkout of the project")
    clone = tmp_path_factory.mktemp("clone") / "repo"
    subprocess.run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(clone)], check=True)
    return clone


def check(repository: Path, frozen: Path, commit: str = "HEAD") -> subprocess.CompletedProcess:
    script = f'set -euo pipefail; source "{SCRIPT}"; echo "want=$want"; echo "packages=$packages"'
    env = {"here": str(repository), "COMMIT": commit, "FROZEN": str(frozen), "PYTHON": sys.executable, "PATH": "/usr/bin:/bin"}
    return subprocess.run(["bash", "-c", script], env=env, capture_output=True, text=True, timeout=300)


def head(repository: Path, rev: str = "HEAD") -> str:
    return subprocess.run(["git", "-C", str(repository), "rev-parse", rev], capture_output=True, text=True, check=True).stdout.strip()


def test_makes_the_worktree_and_names_its_commit_and_libraries(repository, tmp_path):
    frozen = tmp_path / "frozen"
    done = check(repository, frozen)
    assert done.returncode == 0, done.stderr
    assert f"want={head(repository)}" in done.stdout and "torch==" in done.stdout
    assert (frozen / "sb3_fog" / "__init__.py").is_file() and head(frozen) == head(repository)
    again = check(repository, frozen)  # a second start finds it and trains from it
    assert again.returncode == 0 and f"want={head(repository)}" in again.stdout


def test_refuses_a_changed_worktree(repository, tmp_path):
    frozen = tmp_path / "frozen"
    assert check(repository, frozen).returncode == 0
    (frozen / "README.md").write_text("edited by hand\n")
    done = check(repository, frozen)
    assert done.returncode == 1 and "has changes" in done.stderr and "want=" not in done.stdout


def test_refuses_a_worktree_at_another_commit(repository, tmp_path):
    frozen = tmp_path / "frozen"
    assert check(repository, frozen).returncode == 0
    done = check(repository, frozen, commit="HEAD~1")
    assert done.returncode == 1 and "is not at HEAD~1" in done.stderr


def test_a_worktree_whose_registration_was_lost_is_made_again(repository, tmp_path):
    frozen = tmp_path / "frozen"
    assert check(repository, frozen).returncode == 0
    shutil.rmtree(repository / ".git" / "worktrees")  # as in a new clone of the repository
    (frozen / ".git").write_text("gitdir: /nowhere\n")  # and the worktree's link points nowhere
    done = check(repository, frozen)
    assert done.returncode == 0, done.stderr
    assert head(frozen) == head(repository) and list(tmp_path.glob("frozen.broken.*"))
