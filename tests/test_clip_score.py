"""CLIPScore end to end with a tiny randomly initialised open_clip model (no weights, no internet)."""

import json

import gymnasium as gym
import numpy as np
import open_clip
import pytest
import torch as th
from PIL import Image

from sb3_fog.scores import CLIPScore, CLIPWeightsError, Intention, load_clip, scores_from_similarities
from sb3_fog.wrappers import StateScoring

TINY_CLIP = {
    "embed_dim": 32,
    "vision_cfg": {"image_size": 32, "layers": 2, "width": 64, "patch_size": 8},
    "text_cfg": {"context_length": 16, "vocab_size": 49408, "width": 64, "heads": 2, "layers": 2},
}
INTENTIONS = [Intention("the agent stands normally", "the agent flips over"), ("the floor is green", "the floor is orange")]


@pytest.fixture(scope="module")
def clip_dir(tmp_path_factory):
    """A folder laid out like a downloaded open_clip model: config + weights (random)."""
    folder = tmp_path_factory.mktemp("tiny-clip")
    th.manual_seed(0)
    model = open_clip.CLIP(**TINY_CLIP)
    th.save(model.state_dict(), folder / "open_clip_pytorch_model.bin")
    preprocess = {"size": 32, "mean": [0.48, 0.46, 0.41], "std": [0.27, 0.26, 0.28], "interpolation": "bicubic",
                  "resize_mode": "shortest"}
    (folder / "open_clip_config.json").write_text(json.dumps({"model_cfg": TINY_CLIP, "preprocess_cfg": preprocess}))
    return folder


@pytest.fixture(scope="module")
def frames():
    rng = np.random.default_rng(0)
    base = rng.integers(0, 256, size=(1, 48, 48, 3))
    # varied frames: noise plus a per-frame colour shift, so that scores differ between frames
    shifts = np.linspace(-120, 120, 20)[:, None, None, None] * np.array([1.0, -0.5, 0.3])
    return np.clip(base + shifts, 0, 255).astype(np.uint8)


def make_score(clip_dir, **kwargs):
    return CLIPScore(INTENTIONS, model_name=f"local-dir:{clip_dir}", pretrained=None, **kwargs)


def reference_similarities(score, frames):
    """Embeddings computed here, independently of CLIPScore's batching and einsum."""
    with th.no_grad():
        images = th.cat([score.model.encode_image(score.preprocess(frame[None])) for frame in frames]).float()
        texts = score.model.encode_text(score.tokenizer([t for pair in INTENTIONS for t in pair])).float()
    images = images / images.norm(dim=-1, keepdim=True)
    texts = texts / texts.norm(dim=-1, keepdim=True)
    return (images @ texts.T).reshape(len(frames), 2, 2)


def test_loads_from_a_local_folder_with_the_models_preprocessing(clip_dir):
    score = make_score(clip_dir)
    assert score.image_size == (32, 32)
    assert score.mean.flatten().tolist() == pytest.approx([0.48, 0.46, 0.41])
    # same weights as saved
    saved = th.load(clip_dir / "open_clip_pytorch_model.bin")
    assert th.equal(score.model.state_dict()["visual.conv1.weight"], saved["visual.conv1.weight"])


def test_preprocessing_matches_open_clips_own_transform(clip_dir, frames):
    score = make_score(clip_dir)
    transform = open_clip.image_transform(32, is_train=False, mean=(0.48, 0.46, 0.41), std=(0.27, 0.26, 0.28))
    theirs = transform(Image.fromarray(frames[3]))
    ours = score.preprocess(frames[3:4])[0]
    assert ours.shape == theirs.shape
    assert float((ours - theirs).abs().mean()) < 0.05  # bicubic in torch vs PIL differ slightly


def test_batching_gives_the_same_scores_as_one_by_one(clip_dir, frames):
    batched = make_score(clip_dir, batch_size=64, mode="softmax")
    single = make_score(clip_dir, batch_size=1, mode="softmax")
    np.testing.assert_allclose(batched.similarities(frames), single.similarities(frames), atol=1e-5)
    np.testing.assert_allclose(batched.score_batch(frames), single.score_batch(frames), atol=1e-5)


def test_binary_softmax_and_and_against_embeddings_computed_here(clip_dir, frames):
    score = make_score(clip_dir, alpha=0.2)
    cos = reference_similarities(score, frames)
    np.testing.assert_allclose(score.similarities(frames), cos, atol=1e-5)
    first_holds = cos[:, 0, 0] > cos[:, 0, 1]
    both_hold = first_holds & (cos[:, 1, 0] > cos[:, 1, 1])
    np.testing.assert_allclose(score(frames), np.where(both_hold.numpy(), 1.0, 0.2))
    # the single-intention binary score (eq. fs)
    single = CLIPScore(INTENTIONS[0], model=score.model, tokenizer=score.tokenizer, alpha=0.0)
    np.testing.assert_allclose(single(frames), first_holds.float().numpy())
    # softmax (eq. softmax), product over intentions
    soft = CLIPScore(INTENTIONS, model=score.model, tokenizer=score.tokenizer, mode="softmax")
    expected = (th.exp(cos[..., 0]) / (th.exp(cos[..., 0]) + th.exp(cos[..., 1]))).prod(dim=1)
    np.testing.assert_allclose(soft(frames), expected.numpy(), atol=1e-6)
    assert 0 < len(np.unique(single(frames))) and np.all((soft(frames) > 0) & (soft(frames) < 1))


def test_stacked_frames_score_the_latest(clip_dir, frames):
    score = make_score(clip_dir, mode="softmax")
    stacked = np.concatenate([frames[::-1], frames[::-1], frames], axis=-1)  # (B, H, W, 9), newest last
    np.testing.assert_allclose(score(stacked), score(frames), atol=1e-6)


def test_text_embeddings_are_computed_once(clip_dir, frames):
    score = make_score(clip_dir)
    calls = []
    encode_text = score.model.encode_text
    score.model.encode_text = lambda tokens: calls.append(1) or encode_text(tokens)
    score(frames[:4])
    score(frames[4:8])
    assert len(calls) == 1


class ImageEnv(gym.Env):
    """Frames that brighten step by step."""

    observation_space = gym.spaces.Box(0, 255, (48, 48, 3), np.uint8)
    action_space = gym.spaces.Box(-1, 1, (1,))

    def reset(self, *, seed=None, options=None):
        self.t = 0
        return np.zeros((48, 48, 3), np.uint8), {}

    def step(self, action):
        self.t += 1
        return np.full((48, 48, 3), min(10 * self.t, 255), np.uint8), 0.0, False, False, {}


def test_stride_reuses_the_score_for_n_minus_1_frames(clip_dir):
    score = make_score(clip_dir, mode="softmax")
    seen = []
    score_batch = score.score_batch
    score.score_batch = lambda states: seen.append(int(states[0, 0, 0, 0])) or score_batch(states)
    env = StateScoring(ImageEnv(), score, score_every=10)
    env.reset()
    values = [env.step(np.zeros(1))[4]["score"] for _ in range(25)]
    assert seen == [10, 110, 210]  # frames of steps 1, 11 and 21 (brightness 10 t)
    assert len(set(values[0:10])) == 1 and len(set(values[10:20])) == 1
    assert values[0] != values[10]


def test_precision_setting_changes_the_dtype_and_keeps_scores_close(clip_dir, frames):
    fp32 = make_score(clip_dir, mode="softmax")
    bf16 = make_score(clip_dir, mode="softmax", precision="bf16")
    assert bf16.dtype == th.bfloat16 and fp32.dtype == th.float32
    np.testing.assert_allclose(bf16.similarities(frames), fp32.similarities(frames), atol=0.05)
    with pytest.raises(ValueError, match="precision"):
        make_score(clip_dir, precision="int4")


@pytest.mark.skipif(not th.cuda.is_available(), reason="no GPU on this machine")
def test_runs_on_gpu(clip_dir, frames):
    score = make_score(clip_dir, device="cuda", mode="softmax")
    np.testing.assert_allclose(score(frames), make_score(clip_dir, mode="softmax")(frames), atol=1e-3)


def test_missing_weights_say_how_to_provide_them(tmp_path):
    with pytest.raises(CLIPWeightsError, match="no file") as error:
        load_clip("ViT-B-32", pretrained=str(tmp_path / "ViT-B-32.pt"))
    message = str(error.value)
    assert "cache_dir" in message and "local-dir:" in message and "pretrained='/path/to/weights.pt'" in message
    with pytest.raises(CLIPWeightsError, match="local-dir"):
        load_clip(f"local-dir:{tmp_path / 'nothing-here'}", pretrained=None)


def test_weights_help_says_whether_it_read_a_path_a_folder_or_a_tag(tmp_path, monkeypatch):
    folder_message = str(pytest.raises(CLIPWeightsError, load_clip, f"local-dir:{tmp_path / 'gone'}", pretrained=None).value)
    assert "is a local folder, which does not exist" in folder_message

    def no_download(*args, **kwargs):
        raise AssertionError("a bad path or tag reached open_clip, which would try the network")

    monkeypatch.setattr(open_clip, "create_model", no_download)
    missing = tmp_path / "weights" / "ViT-B-32.pt"
    message = str(pytest.raises(CLIPWeightsError, load_clip, "ViT-B-32", pretrained=str(missing)).value)
    assert f"pretrained='{missing}' is read as a checkpoint file path (not a tag to download)" in message
    assert f"pretrained='{missing}', cache_dir" not in message  # not offered as a tag to download
    message = str(pytest.raises(CLIPWeightsError, load_clip, "ViT-B-32", pretrained="openaii").value)
    assert message.startswith("pretrained='openaii' is not a pretrained tag of 'ViT-B-32'; its tags: openai, ")
    assert "pretrained='openaii', cache_dir" not in message and "pretrained='openai', cache_dir" in message
    message = str(pytest.raises(CLIPWeightsError, load_clip, "ViT-Q-99", pretrained="openai").value)
    assert message.startswith("model_name='ViT-Q-99' is not an open_clip model")


def test_bad_intentions_and_modes(clip_dir):
    with pytest.raises(ValueError, match="pair"):
        CLIPScore([("only one",)], model=object(), tokenizer=object())  # type: ignore[list-item]
    with pytest.raises(ValueError, match="mode"):
        scores_from_similarities(th.zeros(1, 1, 2), mode="max")
    with pytest.raises(ValueError, match="both model and tokenizer"):
        CLIPScore(INTENTIONS, model=th.nn.Linear(1, 1))
