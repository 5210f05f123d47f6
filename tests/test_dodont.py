"""DoDont / DoDont+ on small synthetic do / don't videos (a square that moves right vs left)."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from test_pixel_fog import MovingSquare, tiny_pixel_model

from sb3_fog import FoGWrapper
from sb3_fog.dodont import (
    PAPER_LABEL_ACCURACY,
    DoDont,
    InstructionScore,
    frame_pairs,
    random_shift,
    relabel_demonstrations,
    relabel_pairs,
    train_instruction_network,
)
from sb3_fog.evaluation import record_demonstrations
from sb3_fog.scores import StateScore


def square_video(direction, length=12, size=48, seed=0):
    """A bright square moving by 2 px per frame to the right (+1) or left (-1), from a random start."""
    rng = np.random.default_rng(seed)
    x, y = rng.integers(12, size - 17), rng.integers(0, size - 6)
    frames = np.zeros((length + 1, size, size, 3), np.uint8)
    for t in range(length + 1):
        frames[t, y : y + 6, x + 2 * direction * t : x + 2 * direction * t + 6] = 255
    return frames


@pytest.fixture(scope="module")
def trained():
    do = [square_video(+1, seed=s) for s in range(4)]
    dont = [square_video(-1, seed=10 + s) for s in range(4)]
    network, report = train_instruction_network(
        frame_pairs(do),
        frame_pairs(dont),
        target_accuracy=0.95,
        batch_size=64,
        learning_rate=1e-3,
        max_steps=400,
        check_every=20,
        hidden=64,
        seed=0,
    )
    return do, dont, network, report


def test_frame_pairs_and_shift():
    pairs = frame_pairs([square_video(+1, length=3)])
    assert pairs.shape == (3, 6, 48, 48) and pairs.dtype == np.uint8
    np.testing.assert_array_equal(pairs[1, :3], pairs[0, 3:])  # s' of one pair is s of the next
    shifted = random_shift(th.as_tensor(pairs).float())
    assert shifted.shape == pairs.shape and not th.equal(shifted, th.as_tensor(pairs).float())
    with pytest.raises(ValueError, match="RGB frames"):
        frame_pairs([np.zeros((1, 8, 8, 3))])


def test_classifier_learns_the_direction_of_motion(trained):
    do, dont, network, report = trained
    assert report.reached_target and report.accuracy >= 0.95 and report.losses[-1] < report.losses[0]
    # unseen videos: the direction, not the position, decides
    score = InstructionScore(network)
    new_do = np.concatenate([square_video(+1, seed=99)[:-1], square_video(+1, seed=99)[1:]], axis=-1)
    new_dont = np.concatenate([square_video(-1, seed=98)[:-1], square_video(-1, seed=98)[1:]], axis=-1)
    assert score(new_do).mean() > 0.7 and score(new_dont).mean() < 0.3


def test_relabelling_by_a_score_moves_pairs_and_reports_agreement(trained):
    do, dont, _, _ = trained
    # a "CLIP" that calls a frame desirable when the square is in the right half (wrong for some pairs)
    right_half = StateScore(lambda frame: frame[..., 0].sum(axis=0).argmax() >= 24, name="right_half", alpha=0.0)
    result = relabel_demonstrations(do, dont, right_half)
    total = len(frame_pairs(do)) + len(frame_pairs(dont))
    assert len(result.do_pairs) + len(result.dont_pairs) == total
    assert 0.0 < result.accuracy < 1.0 and result.moved_to_dont + result.moved_to_do > 0
    assert result.accuracy == pytest.approx(1 - (result.moved_to_dont + result.moved_to_do) / total)


def test_dodont_uses_the_instruction_score_in_the_reward(trained, tmp_path):
    _, _, network, _ = trained
    # the instruction net was trained on 48x48 frames: a 48x48 MovingSquare
    env = FoGWrapper(
        gym.wrappers.TransformObservation(
            MovingSquare(), lambda o: o[8:56, 8:56], gym.spaces.Box(0, 255, (48, 48, 9), np.uint8)
        ),
        skill_dim=2,
        score=InstructionScore(network),
        phi_net_arch=(16,),
    )
    model = tiny_pixel_model(env, algorithm=DoDont, instruction_coefficient=2.0)
    model.learn(60)
    batch = model.replay_buffer.sample(16)
    rewards, scores = model.relabel_rewards(batch)
    th.testing.assert_close(scores, 2.0 * batch.scores[:, 0])
    # phi trains on the objective re-weighted by the same network, as FoG's (issue 34)
    assert model.weighted_phi_objective
    th.testing.assert_close(model.phi_objective_weights(batch), scores)
    assert float(batch.scores.min()) >= 0.0 and float(batch.scores.max()) <= 1.0
    model.save(tmp_path / "dodont")
    assert DoDont.load(tmp_path / "dodont", device="cpu").instruction_coefficient == 2.0
    with pytest.raises(ValueError, match="instruction_coefficient"):
        DoDont("MultiInputPolicy", env, instruction_coefficient=0.0)


def test_demonstrations_are_recorded_from_a_policy():
    env = FoGWrapper(MovingSquare(episode_length=5), skill_dim=2)
    videos = record_demonstrations(None, env, np.array([[1.0, 0.0], [0.0, 1.0]]))
    assert len(videos) == 2 and videos[0].frames.shape == (6, 64, 64, 3)
    assert videos[0].scores.tolist() == [1.0] * 5  # no score in the env: every reached state counts as fine


def test_kept_demonstrations_show_the_behaviour_most_clearly_first(monkeypatch):
    import sb3_fog.evaluation.rollouts as evaluation_module
    from sb3_fog.evaluation import SkillTrajectory

    # five episodes, undesirable in 0, 1, 2, 6 and 4 of their 8 steps (episode 3: never)
    flipped_steps = [0, 1, 2, 6, 4]
    trajectories = [
        SkillTrajectory(np.zeros(2), np.full((9, 8, 8, 3), i, np.uint8), np.array([0.0] * n + [1.0] * (8 - n)), np.zeros(8))
        for i, n in enumerate(flipped_steps)
    ]
    monkeypatch.setattr(evaluation_module, "rollout_skills", lambda *args, **kwargs: list(trajectories))
    env = FoGWrapper(MovingSquare(episode_length=5), skill_dim=2, score=StateScore(lambda s: np.ones(len(s))))
    skills = np.zeros((5, 2))

    def kept(keep, n):
        return [int(video.frames[0, 0, 0, 0]) for video in record_demonstrations(None, env, skills, keep=keep, max_episodes=n)]

    assert kept("undesirable", 2) == [3, 4]  # the most flipped first, not the first two that flip
    assert kept("undesirable", None) == [3, 4, 2, 1]
    assert kept("desirable", None) == [0]


def test_relabelling_by_given_verdicts_moves_exactly_those_pairs():
    do_pairs, dont_pairs = np.arange(4)[:, None], np.arange(10, 13)[:, None]
    result = relabel_pairs(do_pairs, dont_pairs, do_ok=[True, False, True, True], dont_bad=[False, True, False])
    assert result.do_pairs[:, 0].tolist() == [0, 2, 3, 11] and result.dont_pairs[:, 0].tolist() == [1, 10, 12]
    assert (result.moved_to_dont, result.moved_to_do) == (1, 1) and result.accuracy == pytest.approx(5 / 7)
    with pytest.raises(ValueError, match="one verdict per pair"):
        relabel_pairs(do_pairs, dont_pairs, do_ok=[True], dont_bad=[False, True, False])


def test_relabelling_keeps_each_verdict_with_the_asked_accuracy():
    # DoDont+ as the paper has it: labels about 70% right, not the judge's verdicts as they are
    pairs = np.arange(2000)[:, None]
    do_ok, dont_bad = np.ones(1000, bool), np.zeros(1000, bool)
    clean = relabel_pairs(pairs[:1000], pairs[1000:], do_ok, dont_bad)
    assert clean.label_accuracy == 1.0 and clean.moved_to_do + clean.moved_to_dont == 0
    noisy = relabel_pairs(pairs[:1000], pairs[1000:], do_ok, dont_bad, label_accuracy=PAPER_LABEL_ACCURACY, seed=0)
    assert noisy.label_accuracy == pytest.approx(0.7, abs=0.03)
    assert noisy.accuracy == pytest.approx(noisy.label_accuracy)  # here the judge agrees with every video
    assert (noisy.moved_to_dont + noisy.moved_to_do) / 2000 == pytest.approx(1 - noisy.label_accuracy)
    again = relabel_pairs(pairs[:1000], pairs[1000:], do_ok, dont_bad, label_accuracy=0.7, seed=0)
    np.testing.assert_array_equal(again.do_pairs, noisy.do_pairs)  # seeded
    with pytest.raises(ValueError, match="label_accuracy"):
        relabel_pairs(pairs[:1000], pairs[1000:], do_ok, dont_bad, label_accuracy=1.5)


def test_dodont_plus_command_relabels_at_the_papers_accuracy_and_reports_it(tmp_path):
    from sb3_fog.dodont import load_instruction_network
    from sb3_fog.experiments.dodont_command import main

    # synthetic videos whose recorded verdicts are right: "do" squares move right, "don't" left
    for name, direction, ok in (("do", +1, 1.0), ("dont", -1, 0.0)):
        videos = [square_video(direction, seed=20 * (direction > 0) + s) for s in range(8)]
        arrays = {f"episode_{i}": video for i, video in enumerate(videos)}
        arrays.update({f"scores_{i}": np.full(len(video) - 1, ok, np.float32) for i, video in enumerate(videos)})
        np.savez_compressed(tmp_path / f"{name}.npz", **arrays)
    main(
        [
            "train",
            "--do",
            str(tmp_path / "do.npz"),
            "--dont",
            str(tmp_path / "dont.npz"),
            "--relabel-recorded",
            "--max-steps",
            "3",
            "--batch-size",
            "16",
            "--no-progress",
            "--out",
            str(tmp_path / "plus.pt"),
        ]
    )
    relabelling = load_instruction_network(tmp_path / "plus.pt")[1]["metadata"]["relabelling"]
    assert relabelling["label_accuracy_asked"] == PAPER_LABEL_ACCURACY  # the default
    assert relabelling["label_accuracy"] == pytest.approx(0.7, abs=0.1)  # of 192 labels
    assert 0.0 <= relabelling["network_accuracy"] <= 1.0


@pytest.mark.parametrize("method", ["dodont", "dodont_plus"])  # DoDont+ differs only in its network's data
def test_state_policy_with_a_frame_classifier_through_a_config(method, tmp_path):
    # DoDont's own setting: the instruction network reads camera frames, the policy reads states.
    from sb3_fog.dodont import InstructionNetwork, load_instruction_network, save_instruction_network
    from sb3_fog.experiments.cli import main
    from sb3_fog.experiments.loading import load_config
    from sb3_fog.experiments.runner import train

    network = InstructionNetwork((64, 64), hidden=8)
    path = save_instruction_network(network, tmp_path / "instruction.pt", source="untrained, for the test")
    loaded, info = load_instruction_network(path)
    assert info["metadata"] == {"source": "untrained, for the test"} and info["hidden"] == 8
    pairs = np.random.default_rng(0).integers(0, 255, (3, 64, 64, 6), dtype=np.uint8)
    np.testing.assert_allclose(InstructionScore(loaded)(pairs), InstructionScore(network)(pairs), rtol=1e-6)

    config = load_config(
        "configs/tiny_point.yaml",
        overrides=[
            f"method={method}",
            "env.id=sb3_fog/HalfCheetahFrames-v0",
            "env.skill_dim=4",
            "env.score_key=frames",
            "env.state_normalization=preset",
            "env.kwargs={max_episode_steps: 50}",
            "eval.region=null",
            "eval.n_skills=2",
            f"score={{name: dodont_instruction, kwargs: {{path: {path}}}}}",
            "epochs=2",
            "algo_kwargs.learning_starts=100",
            "algo_kwargs.instruction_coefficient=2.0",
        ],
    )
    result = train(config, tmp_path / "run")
    # the evaluation scored the frames with the network: its outputs, not the default 1
    assert 0.0 < result.report["metrics"]["mean_score"] < 1.0
    model = DoDont.load(tmp_path / "run" / "model.zip", device="cpu")
    assert model.instruction_coefficient == 2.0
    assert model.observation_space.shape == (22,)  # 18 state dims + 4 skill dims: a state policy
    assert model.state_normalization is not None
    assert main(["eval", str(tmp_path / "run" / "model.zip"), "--video-skills", "0"]) == 0


def test_command_line_records_demonstrations_and_trains_the_network(tmp_path, capsys):
    from sb3_fog.dodont import load_instruction_network
    from sb3_fog.experiments.dodont_command import load_episodes, main

    for name, seed in (("do", 0), ("dont", 1)):
        main(
            [
                "record",
                "--skill-dim",
                "2",
                "--env",
                "sb3_fog/HalfCheetahFrames-v0",
                "--frames-key",
                "frames",
                "--episodes",
                "2",
                "--seed",
                str(seed),
                "--out",
                str(tmp_path / f"{name}.npz"),
            ]
        )
    episodes = load_episodes(tmp_path / "do.npz")
    assert len(episodes) == 2 and episodes[0].shape == (201, 64, 64, 3) and episodes[0].dtype == np.uint8
    arguments = [
        "train",
        "--do",
        str(tmp_path / "do.npz"),
        "--dont",
        str(tmp_path / "dont.npz"),
        "--max-steps",
        "2",
        "--batch-size",
        "8",
        "--out",
        str(tmp_path / "net.pt"),
    ]
    main(arguments)
    _, info = load_instruction_network(tmp_path / "net.pt")
    assert info["report"]["steps"] == 2 and info["metadata"]["do"] == [str(tmp_path / "do.npz")]
    # videos of several sources: every file's episodes are used
    with pytest.raises(SystemExit, match=r"left 1200 'do' and 0 'don't' pairs \(moved 800 to 'do'"):
        main(
            [
                *arguments[:4],
                str(tmp_path / "do.npz"),
                *arguments[4:],
                "--relabel-score",
                "pixel_cheetah_left_floor",
                "--label-accuracy",
                "1",
            ]
        )
    # DoDont+: random-action videos stay near x = 0, on the green floor, so the stand-in score calls
    # every pair "do" and nothing is left to learn from: a clear stop, not a crash in training
    with pytest.raises(SystemExit, match=r"left 800 'do' and 0 'don't' pairs \(moved 400 to 'do'"):
        main([*arguments, "--relabel-score", "pixel_cheetah_left_floor", "--label-accuracy", "1"])
    with pytest.raises(SystemExit):
        main(["record", "--env", "sb3_fog/HalfCheetahFrames-v0", "--out", str(tmp_path / "x.npz")])
    # the score picks the episodes: random actions keep the cheetah upright, so none is "undesirable"
    picking = [
        "record",
        "--skill-dim",
        "2",
        "--env",
        "sb3_fog/HalfCheetahFrames-v0",
        "--frames-key",
        "frames",
        "--episodes",
        "1",
        "--candidates",
        "2",
        "--keep-score",
        "halfcheetah_not_flipped",
    ]
    main([*picking, "--keep", "desirable", "--out", str(tmp_path / "upright.npz")])
    assert len(load_episodes(tmp_path / "upright.npz")) == 1
    # the picking score's verdict on every reached state is stored, for DoDont+ without CLIP
    assert load_episodes(tmp_path / "upright.npz", "scores")[0].tolist() == [1.0] * 200
    upright = [
        "train",
        "--do",
        str(tmp_path / "upright.npz"),
        "--dont",
        str(tmp_path / "upright.npz"),
        "--relabel-recorded",
        "--label-accuracy",
        "1",
        "--out",
        str(tmp_path / "plus.pt"),
    ]
    with pytest.raises(
        SystemExit, match=r"by the scores stored by record left 400 'do' and 0 'don't' pairs \(moved 200 to 'do'"
    ):
        main(upright)
    with pytest.raises(SystemExit, match="no scores arrays.*record with --keep-score"):
        main([*arguments, "--relabel-recorded"])
    with pytest.raises(SystemExit, match="not both"):
        main([*upright, "--relabel-score", "pixel_cheetah_left_floor"])
    with pytest.raises(SystemExit, match="none of the 2 episodes was undesirable"):
        main([*picking, "--keep", "undesirable", "--out", str(tmp_path / "flipped.npz")])


def test_record_feeds_an_old_model_the_preset_statistics_it_trained_on(tmp_path):
    # Files saved before models stored their statistics say so with --state-normalization preset.
    from conftest import every_state_desirable, tiny_fog

    from sb3_fog.envs.statistics import StateStatistics
    from sb3_fog.experiments.dodont_command import load_episodes, main

    env = FoGWrapper(
        gym.make("sb3_fog/HalfCheetah-v0", max_episode_steps=20), skill_dim=2, phi_net_arch=(8,), score=every_state_desirable()
    )
    model = tiny_fog(env)
    model.learn(160)
    model.save(tmp_path / "raw.zip")
    record = [
        "record",
        "--model",
        str(tmp_path / "raw.zip"),
        "--env",
        "sb3_fog/HalfCheetahFrames-v0",
        "--frames-key",
        "frames",
        "--episodes",
        "1",
    ]
    main([*record, "--out", str(tmp_path / "raw.npz")])
    main([*record, "--state-normalization", "preset", "--out", str(tmp_path / "preset.npz")])
    raw, preset = load_episodes(tmp_path / "raw.npz")[0], load_episodes(tmp_path / "preset.npz")[0]
    np.testing.assert_array_equal(raw[0], preset[0])  # same reset, then the policy sees other states
    assert not np.array_equal(raw, preset)
    model.state_normalization = StateStatistics(mean=(0.0,) * 18, std=(2.0,) * 18)
    model.save(tmp_path / "other.zip")
    with pytest.raises(SystemExit, match="other state statistics than sb3_fog/HalfCheetahFrames-v0's preset"):
        main(
            [
                *record[:2],
                str(tmp_path / "other.zip"),
                *record[3:],
                "--state-normalization",
                "preset",
                "--out",
                str(tmp_path / "x.npz"),
            ]
        )
    with pytest.raises(SystemExit, match="random actions need none"):
        main(
            [
                "record",
                "--skill-dim",
                "2",
                "--env",
                "sb3_fog/HalfCheetahFrames-v0",
                "--state-normalization",
                "preset",
                "--out",
                str(tmp_path / "x.npz"),
            ]
        )
