"""The README's quick start runs as written: its Python blocks are executed in order, in one namespace."""

from __future__ import annotations

import re
from pathlib import Path

import torch as th

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks(heading: str) -> list[str]:
    """The ```python blocks of the README's section ``heading``."""
    text = README.read_text()
    section = text[text.index(heading) :]
    section = section[: section.index("\n## ", 1)]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def quick_start_blocks() -> list[str]:
    return python_blocks("## Quick start")


def test_every_python_block_of_the_readme_is_run_by_a_test():
    text = README.read_text()
    tested = len(quick_start_blocks()) + len(python_blocks("## Your own env in five steps"))
    assert text.count("```python") == tested


def test_the_quick_start_has_both_paths():
    blocks = quick_start_blocks()
    assert len(blocks) == 2
    assert "FoG(" in blocks[0] and "SAC(" in blocks[1] and "PhiTrainingCallback" in blocks[1]


def test_the_quick_start_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    th.set_num_threads(1)
    namespace: dict = {"__name__": "readme"}
    for block in quick_start_blocks():
        exec(compile(block, str(README), "exec"), namespace)
    model, single = namespace["model"], namespace["single"]
    assert single.get_wrapper_attr("phi") is model.phi and not single.get_wrapper_attr("train_phi")
    assert (tmp_path / "fog_point.zip").exists() and (tmp_path / "sac_point.zip").exists()
    assert sorted(path.name for path in (tmp_path / "checkpoints").iterdir())[:1] == ["sac_1200_steps.zip"]
    printed = capsys.readouterr().out.split()
    assert len(printed) >= 3 and int(printed[-1]) > 0  # the stock model's coverage


def test_your_own_env_recipe_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    th.set_num_threads(1)
    (block,) = python_blocks("## Your own env in five steps")
    namespace: dict = {"__name__": "readme"}
    exec(compile(block, str(README), "exec"), namespace)
    result, layout = namespace["result"], namespace["layout"]
    assert layout.position_dims == (0,) and result.state_coverage >= 1 and len(result.trajectories) == 8
    assert 0.0 <= result.mean_score <= 1.0 and result.flip_percentage is not None
    printed = capsys.readouterr().out.split()
    assert int(printed[-3]) == result.state_coverage
