"""The one table of methods (sb3_fog.registry.METHODS): what reads it, a method added by one record,
guided methods that refuse to train without a score, and saved files that load by their recorded class."""

import json
import zipfile
from pathlib import Path

import gymnasium as gym
import pytest
from conftest import tiny_fog
from stable_baselines3 import SAC
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_fog import DIAYN, FRSAC, METRA, DoDont, FoG, FoGWrapper, GuidedCSF, GuidedDADS, GuidedDIAYN, GuidedLSD
from sb3_fog.applications.saved_models import detect_algorithm, load_model, recorded_class
from sb3_fog.experiments import ConfigError, load_config, train
from sb3_fog.registry import METHODS, MethodSpec, method_names, method_of_class, method_spec
from sb3_fog.scores import point_north
from sb3_fog.wrappers import ScoreReward
from sb3_fog.wrappers.vec_state_scoring import VecStateScoring

REPOSITORY = Path(__file__).resolve().parents[1]
TINY = REPOSITORY / "configs" / "tiny_point.yaml"
COMMITTED_MODELS = sorted((REPOSITORY / "models").glob("*/model.zip"))


def point(score=None, **kwargs):
    return FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=score, **kwargs)


# ---------------------------------------------------------------------------------------- the table
def test_every_record_is_consistent():
    assert list(METHODS) == [spec.name for spec in METHODS.values()]
    for spec in METHODS.values():
        assert spec.saved_class == spec.algorithm.__name__ and spec.algorithm.policy_aliases
        if not spec.learns_skills:  # rewarded with the score: it cannot go without one
            assert spec.needs_score
    guided = {
        "fog",
        "metra_plus",
        "guided_lsd",
        "guided_diayn",
        "guided_dads",
        "guided_csf",
        "dodont",
        "dodont_plus",
        "fr_sac",
    }
    assert {name for name, spec in METHODS.items() if spec.needs_score} == guided
    assert method_of_class("FoG").name == "fog" and method_of_class("DoDont").name == "dodont"  # the first record
    assert method_of_class("NotAClass") is None
    assert "sac" in method_names() and "sac" not in method_names(configurable=True)


@pytest.mark.parametrize("name", ["nope", "FoG", "", None, "fog "])
def test_an_unknown_method_name_is_refused_with_the_known_ones(name):
    with pytest.raises(ValueError, match="unknown method .*choose one of .*diayn, dodont, dodont_plus, fog"):
        method_spec(name)


@pytest.mark.parametrize(
    ("overrides", "key", "message"),
    [
        (["method=fog", "score=null"], "score", "is missing: FoG multiplies METRA's reward .*method: metra"),
        (["method=guided_diayn", "score=null"], "score", "is missing: guided DIAYN"),
        (["method=nope"], "method", "unknown method 'nope'; choose one of csf, dads, diayn, dodont, dodont_plus, fog"),
        (["method=sac"], "method", "unknown method 'sac'"),  # a loader name, not a config method
        (["method=FoG"], "method", "unknown method 'FoG'"),
        (["method=fr_sac", "env.vec_scoring=true"], "env.vec_scoring", "cannot be used with fr_sac"),
        (["env.wrapper_kwargs={train_phi: false}"], "env.wrapper_kwargs", "must be empty: every method trains on a SkillEnv"),
        (["env.wrapper_kwargs={skill_dim: 3}"], "env.wrapper_kwargs", "must be empty"),
        (["method=fr_sac", "env.wrapper_kwargs={train_phi: false}"], "env.wrapper_kwargs", "must be empty"),
    ],
)
def test_configs_are_checked_against_the_methods_record(overrides, key, message):
    with pytest.raises(ConfigError, match=message) as error:
        load_config(TINY, overrides=overrides)
    assert error.value.key == key


def test_older_config_files_with_an_empty_wrapper_kwargs_still_load():
    assert load_config(TINY, overrides=["env.wrapper_kwargs={}"]).env.wrapper_kwargs == {}


class OwnMETRA(METRA):
    """A method of the user's own: METRA under another class name."""


def test_a_method_is_added_by_one_record(tmp_path, monkeypatch):
    monkeypatch.setitem(METHODS, "own_metra", MethodSpec("own_metra", OwnMETRA))
    run = tmp_path / "run"
    config = load_config(TINY, overrides=["method=own_metra", "score=null", "epochs=1", "eval.every=0"])
    train(config, run)
    assert recorded_class(run / "model.zip") == "OwnMETRA" and detect_algorithm(run / "model.zip") == "own_metra"
    assert type(load_model(run / "model.zip")) is OwnMETRA
    assert type(load_model(run / "model.zip", "own_metra")) is OwnMETRA
    with pytest.raises(ValueError, match="holds a OwnMETRA model, not metra's METRA"):
        load_model(run / "model.zip", "metra")


# --------------------------------------------------------------------------- guided methods need scores
@pytest.mark.parametrize(
    ("algorithm", "unguided"),
    [
        (FoG, "METRA"),
        (GuidedDIAYN, "DIAYN"),
        (GuidedLSD, "LSD"),
        (GuidedDADS, "DADS"),
        (GuidedCSF, "CSF"),
        (DoDont, "METRA"),
    ],
)
def test_a_guided_method_refuses_an_env_without_scores_naming_both_fixes(algorithm, unguided):
    model = tiny_fog(point(), algorithm=algorithm, learning_starts=2)
    with pytest.raises(
        ValueError, match=rf"env 0's step info has no 'score': .*FoGWrapper\(env, score=...\).*train {unguided}"
    ):
        model.learn(10)
    assert model.replay_buffer.size() == 0  # refused before anything was stored


def test_a_score_attribute_without_scores_in_the_steps_is_refused():
    env = point()
    env.score = point_north()  # set on the wrapper afterwards: no StateScoring puts it in the info
    with pytest.raises(ValueError, match="has no 'score'"):
        tiny_fog(env, learning_starts=2).learn(10)
    with pytest.raises(ValueError, match="env 1's step info"):  # one env of two without a score
        tiny_fog(DummyVecEnv([lambda: point(point_north()), point]), learning_starts=2).learn(10)


def test_scores_from_vec_state_scoring_or_unguided_methods_train():
    venv = VecStateScoring(make_vec_env(lambda: point(), n_envs=2), point_north())  # the envs have no score of their own
    assert tiny_fog(venv, learning_starts=20, train_freq=(10, "step")).learn(40).num_timesteps == 40
    for algorithm in (METRA, DIAYN):  # they need no score
        assert tiny_fog(point(), algorithm=algorithm, learning_starts=20).learn(40).num_timesteps >= 40


# ---------------------------------------------------------------------------------------- saved files
def forged(source, target, data_update):
    """A copy of the zip ``source`` with its ``data`` json updated (``None`` values removed)."""
    with zipfile.ZipFile(source) as archive, zipfile.ZipFile(target, "w") as copy:
        for item in archive.infolist():
            content = archive.read(item.filename)
            if item.filename == "data":
                data = json.loads(content)
                data.update(data_update)
                content = json.dumps({key: value for key, value in data.items() if value is not None}).encode()
            copy.writestr(item, content)
    return target


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    folder = tmp_path_factory.mktemp("saved")
    tiny_fog(point(point_north())).save(folder / "fog.zip")
    tiny_fog(point(), algorithm=METRA).save(folder / "metra.zip")
    FRSAC(
        "MlpPolicy", ScoreReward(gym.make("sb3_fog/PointNav-v0"), point_north()), device="cpu", policy_kwargs={"net_arch": [8]}
    ).save(folder / "fr_sac.zip")
    SAC("MlpPolicy", point(), device="cpu", policy_kwargs={"net_arch": [8]}).save(folder / "sac.zip")
    return folder


def test_the_recorded_class_decides_the_loader(saved):
    assert [recorded_class(saved / f"{name}.zip") for name in ("fog", "metra", "fr_sac", "sac")] == [
        "FoG",
        "METRA",
        "FRSAC",
        None,
    ]
    assert type(load_model(saved / "fr_sac.zip")) is FRSAC  # recorded: no --algo fr_sac needed
    assert type(load_model(saved / "metra.zip")) is METRA and type(load_model(saved / "sac.zip")) is SAC
    assert type(load_model(saved / "fog.zip", "metra_plus")) is FoG  # METRA+ is FoG's class
    with pytest.raises(ValueError, match="holds a METRA model, not fog's FoG"):
        load_model(saved / "metra.zip", "fog")
    with pytest.raises(ValueError, match="unknown method 'nope'"):
        load_model(saved / "metra.zip", "nope")


def test_a_file_without_a_recorded_class_is_sniffed_or_told(saved, tmp_path):
    old = forged(saved / "metra.zip", tmp_path / "old.zip", {"algorithm_name": None})
    assert recorded_class(old) is None and detect_algorithm(old) == "fog"  # FoG and METRA evaluate alike
    assert type(load_model(old)) is FoG and type(load_model(old, "metra")) is METRA
    old_fr_sac = forged(saved / "fr_sac.zip", tmp_path / "old_fr_sac.zip", {"algorithm_name": None})
    assert type(load_model(old_fr_sac)) is SAC and type(load_model(old_fr_sac, "fr_sac")) is FRSAC


def test_the_gallery_loads_a_run_model_as_its_configs_method(saved, tmp_path):
    from sb3_fog.experiments.gallery import GalleryError, load_run_model

    old_fr_sac = forged(saved / "fr_sac.zip", tmp_path / "old_fr_sac.zip", {"algorithm_name": None})
    assert (
        type(load_run_model(old_fr_sac, load_config(TINY, overrides=["method=fr_sac", "algo_kwargs={device: cpu}"]))) is FRSAC
    )
    with pytest.raises(GalleryError, match="holds a FoG model, not metra's METRA"):
        load_run_model(saved / "fog.zip", load_config(TINY, overrides=["method=metra", "score=null"]))


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("os.system", "records the class 'os.system', which sb3_fog does not load"),
        ("NotAClass", "which sb3_fog does not load .*known: .*FRSAC, FoG"),
        (42, "records a class name that is no name: 42"),
        (["FoG"], "no name"),
        ("SAC", "could not load .* as SAC \\(the class the file records\\)"),  # a FoG file that claims SAC
    ],
)
def test_a_forged_class_name_is_refused(saved, tmp_path, name, message):
    path = forged(saved / "fog.zip", tmp_path / "forged.zip", {"algorithm_name": name})
    with pytest.raises(ValueError, match=message):
        load_model(path)


def test_a_file_that_is_no_model_is_refused(tmp_path):
    (tmp_path / "text.zip").write_text("not a zip")
    with pytest.raises(ValueError, match="not a zip file"):
        load_model(tmp_path / "text.zip")


@pytest.mark.parametrize("path", COMMITTED_MODELS, ids=[path.parent.name for path in COMMITTED_MODELS])
def test_the_committed_models_load_by_their_keys(path):
    assert len(COMMITTED_MODELS) == 4 and recorded_class(path) is None  # saved before the class was recorded
    assert type(load_model(path)) is FoG
    method = "metra" if path.parent.name.endswith("_metra") else "fog"
    assert type(load_model(path, method)) is METHODS[method].algorithm
