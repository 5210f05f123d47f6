"""The repository passes ruff's checks (the rules in pyproject.toml), so CI lints with the tests."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_check_passes() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "--no-cache", str(ROOT)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert "No module named ruff" not in result.stderr, "ruff is a dev extra: pip install -e '.[dev]'"
    assert result.returncode == 0, result.stdout + result.stderr
