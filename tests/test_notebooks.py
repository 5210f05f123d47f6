"""The notebooks: every one runs top to bottom (at a tiny budget: SB3_FOG_NOTEBOOK_TINY=1), and the
outputs committed with them are clean (no machine paths, tracebacks or deprecation messages)."""

import json
import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
#: Nothing of this may appear in a committed notebook's outputs.
FORBIDDEN = ("/work/", "/root/", "/tmp/", "Traceback", "settotalmass", "DeprecationWarning")
#: The most a notebook's outputs may weigh (images and animations included), in bytes.
MAX_OUTPUT_BYTES = 1_000_000
SETUP_IMPORT = "from sb3_fog.applications.notebook import setup_notebook"


def code_cells(book):
    return [cell for cell in book.cells if cell.cell_type == "code"]


def output_texts(output) -> list[str]:
    """The text an output shows: streams, tracebacks and text-like data (not base64 images)."""
    texts = [output.get("text", ""), output.get("ename", ""), output.get("evalue", "")]
    texts += output.get("traceback", [])
    for mime, value in output.get("data", {}).items():
        if mime.startswith("text/") or mime.endswith("json"):
            texts.append(value if isinstance(value, str) else json.dumps(value))
    return [text if isinstance(text, str) else "".join(text) for text in texts]


def test_there_are_notebooks():
    assert len(NOTEBOOKS) >= 5
    assert "05_your_own_env" in [path.stem for path in NOTEBOOKS]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_starts_with_the_shared_setup(path):
    book = nbformat.read(path, as_version=4)
    first = code_cells(book)[0].source
    assert SETUP_IMPORT in first and "setup_notebook()" in first
    # the cell it replaced: nothing of it is copied into the notebook any more
    sources = "\n".join(cell.source for cell in code_cells(book))
    assert "torch.set_num_threads" not in sources and "SB3_FOG_NOTEBOOK_TINY" not in sources


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_committed_outputs_are_clean(path):
    book = nbformat.read(path, as_version=4)
    cells = code_cells(book)
    # committed after one run top to bottom: every code cell executed, in order
    counts = [cell.get("execution_count") for cell in cells]
    assert counts == list(range(1, len(cells) + 1)), f"{path.name}: re-execute it top to bottom (counts {counts})"
    outputs = [output for cell in cells for output in cell.get("outputs", [])]
    assert outputs, f"{path.name} was committed without outputs"
    assert not [output for output in outputs if output.output_type == "error"]
    for output in outputs:
        for text in output_texts(output):
            found = [word for word in FORBIDDEN if word in text]
            assert not found, f"{path.name}: {found} in an output: {text[:300]!r}"
    size = sum(len(json.dumps(output)) for output in outputs)
    assert size < MAX_OUTPUT_BYTES, f"{path.name}: outputs of {size:,} bytes"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, monkeypatch):
    monkeypatch.setenv("SB3_FOG_NOTEBOOK_TINY", "1")
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    book = nbformat.read(path, as_version=4)
    NotebookClient(book, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}).execute()
    errors = [o for cell in code_cells(book) for o in cell.get("outputs", []) if o.output_type == "error"]
    assert not errors
