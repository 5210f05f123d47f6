"""The README's code runs as written: every Python block alone, as a script in a fresh interpreter (what
a reader gets who pastes one block), at the budgets the blocks are written with (a few seconds each);
the shell blocks name commands, modules and files that exist."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: The line the test appends to a block: the facts below, as JSON, after the block has run.
FACTS_MARK = "README-TEST-FACTS "
#: What each Python block must have made, as expressions evaluated in its namespace after it ran,
#: keyed by the section's heading and the block's index in it. A new block needs an entry here.
FACTS: dict[tuple[str, int], dict[str, str]] = {
    ("Quick start", 0): {
        "coverage": "int(result.state_coverage)",
        "region_share": "float(result.region_share)",
        "saved": "__import__('os').path.isfile('fog_point.zip')",
        "steps": "int(model.num_timesteps)",
    },
    ("Quick start", 1): {
        "phi_shared": "single.get_wrapper_attr('phi') is model.phi",
        "single_trains_phi": "bool(single.get_wrapper_attr('train_phi'))",
        "saved": "__import__('os').path.isfile('sac_point.zip')",
        "first_checkpoint": "sorted(__import__('os').listdir('checkpoints'))[0]",
    },
    ("Your own env in five steps", 0): {
        "position_dims": "list(layout.position_dims)",
        "coverage": "int(result.state_coverage)",
        "trajectories": "len(result.trajectories)",
        "mean_score": "float(result.mean_score)",
        "has_flips": "result.flip_percentage is not None",
    },
}


def sections() -> dict[str, str]:
    """The README's ``## `` sections by heading."""
    parts = re.split(r"^## (.+)$", README.read_text(encoding="utf-8"), flags=re.M)
    return {heading.strip(): body for heading, body in zip(parts[1::2], parts[2::2], strict=True)}


def blocks(language: str) -> list[tuple[str, int, str]]:
    """``(section, index in the section, code)`` of every ```language block."""
    found = []
    for heading, body in sections().items():
        for index, code in enumerate(re.findall(rf"^```{language}\n(.*?)^```", body, flags=re.S | re.M)):
            found.append((heading, index, code))
    return found


PYTHON_BLOCKS = blocks("python")


def test_every_python_block_of_the_readme_is_run_by_the_test():
    assert README.read_text(encoding="utf-8").count("```python") == len(PYTHON_BLOCKS)
    assert {(heading, index) for heading, index, _ in PYTHON_BLOCKS} == set(FACTS)


def test_the_quick_start_has_both_paths():
    quick = [code for heading, _, code in PYTHON_BLOCKS if heading == "Quick start"]
    assert len(quick) == 2
    assert "FoG(" in quick[0] and "SAC(" in quick[1] and "PhiTrainingCallback" in quick[1]


def run_alone(code: str, facts: dict[str, str], folder: Path) -> tuple[dict, list[str]]:
    """Run ``code`` as a script of its own in a fresh interpreter in ``folder``; return the facts and what it printed."""
    check = f"\nimport json as _json\nprint({FACTS_MARK!r} + _json.dumps({{{', '.join(f'{k!r}: {v}' for k, v in facts.items())}}}))\n"
    script = folder / "block.py"
    script.write_text(code + check, encoding="utf-8")
    # one thread per library: the machine's other cores belong to other tests (the budgets are tiny anyway)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    result = subprocess.run([sys.executable, str(script)], cwd=folder, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, f"the block failed on its own:\n{result.stderr[-3000:]}"
    lines = result.stdout.splitlines()
    mark = next(line for line in lines if line.startswith(FACTS_MARK))
    return json.loads(mark[len(FACTS_MARK):]), [line for line in lines if not line.startswith(FACTS_MARK)]


@pytest.mark.parametrize(("heading", "index", "code"), PYTHON_BLOCKS, ids=[f"{h}-{i}" for h, i, _ in PYTHON_BLOCKS])
def test_the_python_block_runs_alone_as_written(heading, index, code, tmp_path):
    facts, printed = run_alone(code, FACTS[(heading, index)], tmp_path)
    words = " ".join(printed).split()
    if (heading, index) == ("Quick start", 0):
        assert facts["saved"] and facts["steps"] == 2_400 and facts["coverage"] > 0
        assert words[-2:] == [str(facts["coverage"]), repr(facts["region_share"])]
    elif (heading, index) == ("Quick start", 1):
        assert facts["phi_shared"] and not facts["single_trains_phi"] and facts["saved"]
        assert facts["first_checkpoint"] == "sac_1200_steps.zip"
        assert int(words[-1]) > 0  # the stock model's coverage
    else:
        assert facts["position_dims"] == [0] and facts["coverage"] >= 1 and facts["trajectories"] == 8
        assert 0.0 <= facts["mean_score"] <= 1.0 and facts["has_flips"]
        assert int(words[-3]) == facts["coverage"]


def shell_commands() -> list[list[str]]:
    """The commands of the README's shell blocks, comments and ``[optional parts]`` dropped."""
    commands = []
    for _, _, code in blocks("bash"):
        for line in code.splitlines():
            line = re.sub(r"\[[^\]]*\]", "", line.split("#", 1)[0]).strip()
            if line:
                commands.append(shlex.split(line))
    return commands


def test_the_shell_blocks_name_what_exists():
    """The shell blocks train for minutes to hours, so they are not run; what they name must exist."""
    from sb3_fog.experiments.cli import build_parser

    # the usage line lists them: "sb3-fog [-h] {train,eval,...} ..."
    subcommands = set(re.search(r"\{([^}]*)\}", build_parser().format_usage()).group(1).split(","))
    jobs = set(re.findall(r"^    ([a-z]+)\)", (ROOT / "run.sh").read_text(), flags=re.M))
    commands = shell_commands()
    assert commands
    for words in commands:
        if words[0] == "./run.sh":
            assert words[1] in jobs, words
        elif words[0] == "sb3-fog":
            assert words[1] in subcommands, words
        elif words[:2] == ["python", "-m"]:
            assert importlib.util.find_spec(words[2]) is not None, words
        for word in words[1:]:
            # a path the reader does not make: a config, a committed model; run folders are made by training
            if re.match(r"^(configs|models)/", word) and "*" not in word:
                assert (ROOT / word).exists(), f"{word} in {' '.join(words)}"


def test_the_notebooks_section_says_how_to_open_and_run_them():
    """The venv has no Jupyter of its own: the README names the command that installs it, and the tiny budget."""
    text = sections()["Notebooks"]
    assert "./run.sh notebooks" in text and '".[notebooks]"' in text
    assert "SB3_FOG_NOTEBOOK_TINY=1" in text and "jupyter nbconvert --to notebook --execute" in text
    jobs = re.findall(r"^    ([a-z]+)\)", (ROOT / "run.sh").read_text(), flags=re.M)
    assert "notebooks" in jobs
