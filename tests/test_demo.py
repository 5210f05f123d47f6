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
