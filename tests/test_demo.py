import pytest

from sb3_fog.applications.demo import main, train_point
from sb3_fog.evaluation.reevaluation import cpu_name


def test_demo_runs_end_to_end_and_writes_the_figure(tmp_path, capsys):
    out = tmp_path / "skills.png"
    main(["--timesteps", "2400", "--out", str(out)])
    printed = capsys.readouterr().out
    assert all(f"{method}: state coverage" in printed for method in ("random", "metra", "fog"))
    assert out.stat().st_size > 5_000


def test_unknown_method():
    with pytest.raises(ValueError, match="method must be one of"):
        train_point("lsd", seed=0, timesteps=10)


#: How far a re-evaluation of a committed model may be from its run's metrics.json. On the machine the
#: runs trained on (a Xeon, AVX-512) it is exact; on another CPU floating point rounds differently
#: (AVX2 instead of AVX-512 code paths in MKL / oneDNN / ATen and MuJoCo, other BLAS kernels), an
#: action differs in its last bits, 200 steps of contact physics amplify it and a skill or two end
#: otherwise: on a 2-vCPU AMD EPYC FoG flips in 12.5% (run: 10.4%), METRA in 50.0% (52.1%), 46 cells (47).
#: Two skills of 48 in flips, three cells of coverage; more would mean another model, not another CPU.
FLIP_TOLERANCE_SKILLS = 2
COVERAGE_TOLERANCE_CELLS = 3
N_SKILLS = 48


def test_the_committed_models_load_and_evaluate_as_their_runs_recorded(tmp_path, capsys):
    """The models under models/ load, and their 48 skills give what the run's final evaluation gave,
    within the cross-CPU tolerances above; the demo says that its numbers are a re-evaluation."""
    import json

    from sb3_fog.applications.demo import MODELS_DIR, PRETRAINED

    out = tmp_path / "hc.png"
    main(["--pretrained", "--out", str(out)])
    assert out.stat().st_size > 10_000
    printed = capsys.readouterr().out
    assert "METRA, seed" in printed and "FoG, seed" in printed
    results = {}
    for name in PRETRAINED:
        recorded = json.loads((MODELS_DIR / name / "metrics.json").read_text())["metrics"]
        label = "FoG" if name.endswith("_fog") else "METRA"
        line = next(line for line in printed.splitlines() if line.startswith(label + ", seed"))
        flips = float(line.split("flips")[1].split("%")[0])
        coverage = int(line.split("state coverage")[1].split("cells")[0])
        assert abs(flips - recorded["flip_percentage"]) <= 100 * FLIP_TOLERANCE_SKILLS / N_SKILLS + 1e-6, (name, line)
        assert abs(coverage - recorded["state_coverage"]) <= COVERAGE_TOLERANCE_CELLS, (name, line)
        # labelled as a re-evaluation, with the CPU and what the run recorded beside it
        assert f"re-evaluated on {cpu_name()}; the run recorded {recorded['flip_percentage']:.1f}% flips" in line, line
        results[name] = flips
    assert results["halfcheetah_noflip_fog"] < results["halfcheetah_noflip_metra"]


def test_pretrained_without_the_models_says_where_they_live(tmp_path):
    from sb3_fog.applications.demo import evaluate_pretrained

    with pytest.raises(FileNotFoundError, match="repository's models/ folder"):
        evaluate_pretrained("halfcheetah_noflip_fog", models_dir=tmp_path)
