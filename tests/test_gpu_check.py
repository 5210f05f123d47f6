"""benchmarks/gpu_check.sh at its tiny CPU setting: every section measured, the ratios, and the budget's skips."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")  # the check's pixel frames render headless, as the pixel tests do

import pytest  # noqa: E402

from sb3_fog.envs.rendering import backend_available  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "gpu_check.sh"
SECTIONS = ["metra_pixel", "fog_pixel_N2", "fog_pixel_N1", "fog_pixel_N10", "metra_state"]

_BACKEND = os.environ["MUJOCO_GL"]
if _BACKEND in ("egl", "osmesa") and not backend_available(_BACKEND):
    pytest.skip(f"MUJOCO_GL={_BACKEND} but its libraries are not installed", allow_module_level=True)


def run_check(out: Path, *extra: str) -> dict[str, Any]:
    completed = subprocess.run(
        ["bash", str(SCRIPT), "--tiny", "--device", "cpu", "--out", str(out), *extra],
        capture_output=True, text=True, timeout=180, cwd=ROOT, env={**os.environ, "MUJOCO_GL": _BACKEND},
    )
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert f"wrote {out}" in completed.stdout
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> dict[str, Any]:
    return run_check(tmp_path_factory.mktemp("gpu-check") / "nested" / "gpu.json")


def test_every_section_is_measured_with_positive_times(tiny):
    assert tiny["tiny"] is True and tiny["finished"] is True
    assert tiny["skipped"] == {}, tiny["skipped"]
    assert tiny["order"] == SECTIONS and set(tiny["sections"]) == set(SECTIONS)
    metra = tiny["sections"]["metra_pixel"]
    for key in ("collect_s", "grad_step_s", "epoch_s", "buffer_sample_s", "duration_s"):
        assert metra[key] > 0, key
    assert metra["epoch_s"] == pytest.approx(metra["collect_s"] + tiny["setting"]["epoch_grad_steps"] * metra["grad_step_s"])
    frames = {}
    for every in (1, 2, 10):
        fog = tiny["sections"][f"fog_pixel_N{every}"]
        assert fog["N"] == every
        for key in ("collect_s", "score_s", "grad_step_s", "epoch_s"):
            assert fog[key] > 0, (every, key)
        frames[every] = fog["scored_frames"]
    assert frames[1] == tiny["setting"]["n_envs"] * tiny["setting"]["steps"]  # every frame of every env
    assert frames[1] > frames[2] > frames[10] > 0
    assert tiny["sections"]["fog_pixel_N2"]["clip_load_s"] > 0  # the first stride loads CLIP and builds FoG
    state = tiny["sections"]["metra_state"]
    assert state["epoch_s"] > 0 and state["grad_step_ms"] > 0 and state["epochs_timed"] >= 1
    for row in tiny["sections"].values():
        assert row["peak_gpu_memory_bytes"] is None  # no GPU memory on a CPU


def test_ratios_and_targets(tiny):
    ratios = tiny["ratios"]
    assert set(ratios) == {"1", "2", "10"} and all(ratio > 0 for ratio in ratios.values())
    for every, ratio in ratios.items():
        fog = tiny["sections"][f"fog_pixel_N{every}"]
        assert fog["fog_over_metra"] == pytest.approx(ratio)
        assert ratio == pytest.approx(fog["epoch_s"] / tiny["sections"]["metra_pixel"]["epoch_s"])
    targets = tiny["targets"]
    assert targets["fog_N2_over_metra"]["target"] == 1.2 and targets["fog_N2_epoch_s"]["target"] == pytest.approx(10.8)
    assert all(target["met"] is None for target in targets.values())  # the tiny setting judges nothing


def test_device_description(tiny):
    device = tiny["device"]
    assert device["type"] == "cpu" and isinstance(device["name"], str) and device["name"]
    assert device["torch"] and device["torch_threads"] == 1
    assert 0 < tiny["wall_s"] <= tiny["budget_s"]
    from sb3_fog.metra.policies import cpu_has_bf16

    # bf16 CNNs where the CPU has the instructions, float32 elsewhere (said in the JSON either way)
    assert tiny["setting"]["cnn_precision"] == ("bf16" if cpu_has_bf16() else "fp32")


def test_a_small_budget_skips_the_later_sections_and_says_why(tiny, tmp_path):
    # Enough for the first section (as long as it took in the last run) and half of it again, not for FoG's
    # set-up after it, which needs at least as long again: FoG's strides are skipped (or interrupted). The
    # budget comes from timings, and a loaded machine can run the next check much faster than the one
    # timed: if FoG's strides all fit, the budget is derived again from that faster run (at most twice).
    fog_sections = ("fog_pixel_N2", "fog_pixel_N1", "fog_pixel_N10")
    timings = tiny
    for _ in range(3):
        metra = timings["sections"]["metra_pixel"]
        budget = metra["started_s"] + 1.5 * metra["duration_s"] + 1.0
        result = run_check(tmp_path / "gpu.json", "--budget-s", f"{budget:.2f}")
        if all(name in result["skipped"] for name in fog_sections) or "metra_pixel" not in result["sections"]:
            break
        timings = result
    assert result["budget_s"] == pytest.approx(budget, abs=0.01)
    assert result["wall_s"] <= budget + 2.0
    assert set(result["sections"]).isdisjoint(result["skipped"])
    assert set(result["sections"]) | set(result["skipped"]) == set(SECTIONS)
    for name in fog_sections:
        assert name in result["skipped"], name
    assert all("budget" in reason for reason in result["skipped"].values()), result["skipped"]
    assert result["finished"] is (not any(reason.startswith("interrupted") for reason in result["skipped"].values()))
