import pytest

from sb3_fog.demo import main, train_point


def test_demo_runs_end_to_end_and_writes_the_figure(tmp_path, capsys):
    out = tmp_path / "skills.png"
    main(["--timesteps", "2400", "--out", str(out)])
    printed = capsys.readouterr().out
    assert all(f"{method}: state coverage" in printed for method in ("random", "metra", "fog"))
    assert out.stat().st_size > 5_000


def test_unknown_method():
    with pytest.raises(ValueError, match="method must be one of"):
        train_point("lsd", seed=0, timesteps=10)


def test_the_committed_models_load_and_evaluate_as_their_runs_recorded(tmp_path, capsys):
    """The models under models/ load, and their 48 skills give what the run's final evaluation gave.

    Inference on another CPU can round differently and change a trajectory or two: hence the
    tolerances (one skill is 2.1 points of flips)."""
    import json

    from sb3_fog.demo import MODELS_DIR, PRETRAINED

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
        assert abs(flips - recorded["flip_percentage"]) <= 4.2 + 1e-6, (name, line)
        assert abs(coverage - recorded["state_coverage"]) <= 3, (name, line)
        results[name] = flips
    assert results["halfcheetah_noflip_fog"] < results["halfcheetah_noflip_metra"]


def test_pretrained_without_the_models_says_where_they_live(tmp_path):
    from sb3_fog.demo import evaluate_pretrained

    with pytest.raises(FileNotFoundError, match="repository's models/ folder"):
        evaluate_pretrained("halfcheetah_noflip_fog", models_dir=tmp_path)
