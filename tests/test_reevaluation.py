"""Re-evaluations are labelled as such, and the documents that quote committed numbers say they depend on the CPU."""

from __future__ import annotations

import json
from pathlib import Path

import nbformat
import pytest

from sb3_fog.evaluation.reevaluation import cpu_name, differs, recorded_comparison, recorded_metrics, reevaluation_label

ROOT = Path(__file__).resolve().parents[1]
#: The committed HalfCheetah models' final evaluations as their runs wrote them (on the Xeon).
COMMITTED = ("10.4%", "52.1%")
#: Where the documents explain why a re-evaluation can differ.
EXPLANATION = "evaluation.md#re-evaluating-a-saved-model"


def test_cpu_name_is_a_name():
    assert cpu_name().strip() == cpu_name() and cpu_name()


def test_the_label_names_the_cpu_and_what_the_run_recorded():
    now = {"flip_percentage": 12.5, "state_coverage": 66.0, "mean_score": 0.99}
    recorded = {"flip_percentage": 10.416666, "state_coverage": 66.0}
    assert (
        reevaluation_label(now, recorded, cpu="AMD EPYC") == "re-evaluated on AMD EPYC; the run recorded 10.4% flips, 66 cells"
    )
    assert reevaluation_label(now, {}, cpu="AMD EPYC") == "re-evaluated on AMD EPYC"
    assert recorded_comparison({"state_coverage": 3.0}, recorded) == "the run recorded 66 cells"  # no flips: not compared
    assert differs(now, recorded) and not differs(now, {**recorded, "flip_percentage": 12.5})


def test_recorded_metrics_reads_a_run_folder(tmp_path):
    assert recorded_metrics(tmp_path) == {}
    (tmp_path / "metrics.json").write_text(json.dumps({"metrics": {"state_coverage": 5, "flag": True, "note": "x"}}))
    assert recorded_metrics(tmp_path) == {"state_coverage": 5.0}
    (tmp_path / "metrics.json").write_text("[1, 2")
    assert recorded_metrics(tmp_path) == {}


def markdown_of(path: Path) -> str:
    if path.suffix == ".ipynb":
        book = nbformat.read(path, as_version=4)
        return "\n".join(cell.source for cell in book.cells if cell.cell_type == "markdown")
    return path.read_text(encoding="utf-8")


@pytest.mark.parametrize("document", ["README.md", "models/README.md", "notebooks/02_halfcheetah_no_flip.ipynb"], ids=str)
def test_documents_quoting_committed_numbers_say_they_depend_on_the_cpu(document):
    text = markdown_of(ROOT / document)
    if not any(number in text for number in COMMITTED) and "metrics.json" not in text:
        pytest.skip(f"{document} quotes no committed number and compares nothing with metrics.json")
    assert "another CPU" in text and EXPLANATION in text, f"{document}: say where the numbers depend on the CPU"
    # the claim the reviewer found wrong on an AMD host: exact reproduction, without a word of the machine
    assert "so it gives the numbers\nthe training run wrote" not in text


def test_the_explanation_exists():
    text = (ROOT / "docs" / "evaluation.md").read_text(encoding="utf-8")
    assert "## Re-evaluating a saved model" in text and "AVX2" in text
