"""``sb3-fog`` is the one command: every command line of sb3_fog is a subcommand, listed by
``sb3-fog --help``; ``python -m`` of each module and ``sb3-fog-llm-score`` stay as aliases."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sb3_fog.experiments.cli import ROUTED, build_parser, main

#: Each subcommand and the module whose ``python -m`` runs the same command line.
SUBCOMMANDS = {
    "train": None, "eval": "sb3_fog.applications.saved_models", "sweep": None, "report": None, "export": None, "validate": None,
    "gallery": None, "demo": "sb3_fog.applications.demo", "llm-score": "sb3_fog.llm", "dodont": "sb3_fog.experiments.dodont_command",
    "judge": "sb3_fog.judge",
}  # fmt: skip


def run_sb3_fog(*arguments: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "sb3_fog", *arguments], capture_output=True, text=True, env=env, timeout=300)


def test_the_parser_has_every_command_line():
    commands = next(action for action in build_parser()._actions if action.dest == "command")
    assert list(commands.choices) == list(SUBCOMMANDS)
    assert set(ROUTED) <= set(SUBCOMMANDS)


@pytest.mark.parametrize("command", list(SUBCOMMANDS))
def test_each_subcommand_has_its_help(command, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([command, "--help"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: sb3-fog {command} ")


def test_help_lists_every_subcommand():
    listing = run_sb3_fog("--help")  # python -m sb3_fog: the sb3-fog command
    assert listing.returncode == 0 and listing.stdout.startswith("usage: sb3-fog [-h]")
    for command in SUBCOMMANDS:
        assert f"\n    {command} " in listing.stdout, command


@pytest.mark.parametrize(("arguments", "message"), [
    (["bogus", "--help"], "sb3-fog: error: argument command: invalid choice: 'bogus' (choose from 'train', 'eval',"),
    ([], "sb3-fog: error: the following arguments are required: command"),
])  # fmt: skip
def test_an_unknown_or_missing_subcommand_is_a_usage_error(arguments, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(arguments)
    captured = capsys.readouterr()
    assert exit_info.value.code == 2 and captured.out == ""
    assert captured.err.splitlines()[-1].startswith(message), captured.err


#: Runs each module's ``python -m`` alias with ``--help`` in one interpreter; prints their usage lines.
ALIASES = """
import contextlib, io, json, runpy, sys

usages = {{}}
for module in {modules!r}:
    sys.argv = [module, "--help"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        runpy.run_module(module, run_name="__main__", alter_sys=True)
    usages[module] = out.getvalue().splitlines()[0]
print(json.dumps(usages))
"""


def test_the_python_m_aliases_run_the_same_command_lines():
    modules = [module for module in SUBCOMMANDS.values() if module is not None]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    script = textwrap.dedent(ALIASES.format(modules=modules))
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert result.returncode == 0, result.stderr[-3000:]
    usages = json.loads(result.stdout.strip().splitlines()[-1])
    for module in modules:
        assert usages[module].startswith(f"usage: python -m {module} "), usages[module]


def test_the_installed_console_scripts_route_to_the_same_main():
    scripts = Path(sys.executable).parent
    if not (scripts / "sb3-fog").exists():
        pytest.skip("sb3-fog is not installed beside this interpreter (pip install -e .)")
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    for script, first in (("sb3-fog", "usage: sb3-fog [-h]"), ("sb3-fog-llm-score", "usage: sb3-fog llm-score [-h]")):
        result = subprocess.run([str(scripts / script), "--help"], capture_output=True, text=True, env=env, timeout=300)
        assert result.returncode == 0 and result.stdout.startswith(first), (script, result.stdout[:200])
