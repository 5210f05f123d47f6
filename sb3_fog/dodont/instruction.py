"""DoDont's instruction network: a classifier of adjacent frame pairs trained on do / don't videos.

DoDont (Kim et al., 2024) learns from a few demonstrations of what to do and what not to do: an
*instruction network* ``p(s, s')`` in [0, 1] is trained with binary cross-entropy to tell the
adjacent frame pairs of "do" videos (label 1) from those of "don't" videos (label 0), frozen, and
multiplies METRA's reward (:class:`sb3_fog.dodont.DoDont`). Here it has METRA's encoder (4 conv
layers) on the two frames stacked along channels, then 3 fully connected layers, and a
tanh-bounded output ``(tanh(x) + 1) / 2``; training uses random-shift augmentation (pad 4, random
crop), Adam 1e-4, batches of 1024, and stops at a target accuracy (the FoG paper: 97%).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from torch import nn
from torch.nn import functional as F
from tqdm import tqdm  # not tqdm.auto: in a notebook without ipywidgets it warns at import

from sb3_fog.networks import MetraCNN
from sb3_fog.scores.base import Score


def frame_pairs(episodes: Sequence[np.ndarray]) -> np.ndarray:
    """Adjacent RGB frame pairs of episodes ``(T + 1, H, W, 3)`` -> ``(sum T, 6, H, W)`` uint8, channels first."""
    pairs = []
    for episode in episodes:
        episode = np.asarray(episode, dtype=np.uint8)
        if episode.ndim != 4 or episode.shape[-1] != 3 or len(episode) < 2:
            raise ValueError(f"an episode is an array of >= 2 RGB frames (T + 1, H, W, 3), got shape {episode.shape}")
        pairs.append(np.concatenate([episode[:-1], episode[1:]], axis=-1).transpose(0, 3, 1, 2))
    return np.concatenate(pairs)


def random_shift(images: th.Tensor, pad: int = 4) -> th.Tensor:
    """DrQ's augmentation: replicate-pad by ``pad`` pixels and crop back at a random offset per image."""
    batch, _, height, width = images.shape
    padded = F.pad(images, (pad, pad, pad, pad), mode="replicate")
    rows = th.randint(0, 2 * pad + 1, (batch,), device=images.device)
    cols = th.randint(0, 2 * pad + 1, (batch,), device=images.device)
    index_rows = (rows[:, None] + th.arange(height, device=images.device)[None])[:, None, :, None]
    index_cols = (cols[:, None] + th.arange(width, device=images.device)[None])[:, None, None, :]
    batch_index = th.arange(batch, device=images.device)[:, None, None, None]
    channels = th.arange(images.shape[1], device=images.device)[None, :, None, None]
    return padded[batch_index, channels, index_rows, index_cols]


class InstructionNetwork(nn.Module):
    """``p(s, s')`` in [0, 1]: MetraCNN on the stacked pair, 3 linear layers, ``(tanh + 1) / 2``.

    :param frame_shape: ``(H, W)`` of one frame.
    :param hidden: width of the two hidden linear layers.
    """

    def __init__(self, frame_shape: tuple[int, int] = (64, 64), hidden: int = 1024) -> None:
        super().__init__()
        self.frame_shape = tuple(frame_shape)
        self.hidden = hidden
        self.encoder = MetraCNN(in_channels=6)
        features = self.encoder.output_dim((6, *frame_shape))
        self.head = nn.Sequential(nn.Linear(features, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def forward(self, pairs: th.Tensor) -> th.Tensor:
        return (th.tanh(self.head(self.encoder(pairs)).squeeze(-1)) + 1.0) / 2.0


@dataclass
class TrainingReport:
    """How training went: steps taken, the final accuracy on the (unaugmented) pairs, the loss curve."""

    steps: int
    accuracy: float
    reached_target: bool
    losses: list[float] = field(default_factory=list)


def pair_accuracy(network: InstructionNetwork, pairs: np.ndarray, labels: np.ndarray, batch_size: int = 256) -> float:
    """Share of pairs where ``p > 0.5`` equals the label."""
    network.eval()
    device = next(network.parameters()).device
    with th.no_grad():
        predictions = np.concatenate([
            (network(th.as_tensor(pairs[i : i + batch_size], device=device)) > 0.5).cpu().numpy()
            for i in range(0, len(pairs), batch_size)
        ])
    network.train()
    return float(np.mean(predictions == labels.astype(bool)))


def train_instruction_network(
    do_pairs: np.ndarray,
    dont_pairs: np.ndarray,
    target_accuracy: float = 0.97,
    batch_size: int = 1024,
    learning_rate: float = 1e-4,
    max_steps: int = 5_000,
    check_every: int = 50,
    hidden: int = 1024,
    device: str = "cpu",
    seed: int = 0,
    progress_bar: bool = False,
) -> tuple[InstructionNetwork, TrainingReport]:
    """Train the instruction network on do (label 1) and don't (label 0) frame pairs.

    :param do_pairs: ``(N, 6, H, W)`` uint8 pairs from "do" videos (:func:`frame_pairs`).
    :param dont_pairs: the same from "don't" videos.
    :param target_accuracy: stop once the accuracy on all pairs (no augmentation) reaches it.
    :param batch_size: pairs per step (DoDont: 1024), balanced between the two classes.
    :param learning_rate: Adam's learning rate (DoDont: 1e-4).
    :param max_steps: give up after this many steps (the report says whether the target was met).
    :param check_every: steps between accuracy checks.
    :param hidden: width of the hidden linear layers.
    :param device: torch device.
    :param seed: seed of initialisation, batches and augmentation.
    :param progress_bar: show steps, loss and the last accuracy check (tqdm); a CPU run at batch
        1024 takes seconds per step.
    """
    if len(do_pairs) == 0 or len(dont_pairs) == 0:
        raise ValueError("need frame pairs of both 'do' and 'don't' demonstrations")
    th.manual_seed(seed)
    rng = np.random.default_rng(seed)
    network = InstructionNetwork(tuple(do_pairs.shape[-2:]), hidden=hidden).to(device)  # type: ignore[arg-type]
    optimizer = th.optim.Adam(network.parameters(), lr=learning_rate)
    pairs = np.concatenate([do_pairs, dont_pairs])
    labels = np.concatenate([np.ones(len(do_pairs)), np.zeros(len(dont_pairs))]).astype(np.float32)
    report = TrainingReport(steps=0, accuracy=0.0, reached_target=False)
    half = batch_size // 2
    steps = tqdm(range(1, max_steps + 1), desc="instruction network", disable=not progress_bar, leave=False)
    for step in steps:
        index = np.concatenate([rng.integers(len(do_pairs), size=half), len(do_pairs) + rng.integers(len(dont_pairs), size=half)])
        batch = random_shift(th.as_tensor(pairs[index], device=device).float()) / 255.0
        probabilities = network(batch).clamp(1e-6, 1 - 1e-6)
        loss = F.binary_cross_entropy(probabilities, th.as_tensor(labels[index], device=device))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        report.losses.append(loss.item())
        report.steps = step
        if step % check_every == 0 or step == max_steps:
            report.accuracy = pair_accuracy(network, pairs, labels)
            steps.set_postfix(loss=f"{report.losses[-1]:.3f}", accuracy=f"{report.accuracy:.3f}")
            if report.accuracy >= target_accuracy:
                report.reached_target = True
                break
    network.eval()
    return network, report


def save_instruction_network(
    network: InstructionNetwork, path: str | Path, report: TrainingReport | None = None, **metadata: Any
) -> Path:
    """Save a trained network (weights, shape and what it was trained on) to one ``.pt`` file.

    :param network: the trained network.
    :param path: the file to write.
    :param report: the training report (accuracy, steps) to keep beside the weights.
    :param metadata: anything JSON-serialisable worth keeping (demonstration sources, relabelling).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    info = {
        "frame_shape": list(network.frame_shape),
        "hidden": network.hidden,
        "report": None if report is None else {k: v for k, v in asdict(report).items() if k != "losses"},
        "metadata": metadata,
    }
    json.dumps(info)  # fail here, not at load time, on metadata that JSON cannot hold
    th.save({"state_dict": network.state_dict(), "info": info}, path)
    return path


def load_instruction_network(path: str | Path, device: str = "cpu") -> tuple[InstructionNetwork, dict[str, Any]]:
    """Load what :func:`save_instruction_network` wrote: the frozen network and its info."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no instruction network file at {path} (sb3-fog dodont train writes one)")
    saved = th.load(path, map_location=device, weights_only=True)
    info = saved["info"]
    network = InstructionNetwork(tuple(info["frame_shape"]), hidden=int(info["hidden"]))  # type: ignore[arg-type]
    network.load_state_dict(saved["state_dict"])
    return network.to(device).eval(), info


class InstructionScore(Score):
    """The frozen instruction network as a score of stacked frames ``(B, H, W, 3k)``, k >= 2.

    The last two frames of each observation are the adjacent pair ``(s, s')``.

    :param network: a trained :class:`InstructionNetwork`.
    :param batch_size: pairs per forward pass.
    """

    name = "dodont_instruction"

    def __init__(self, network: InstructionNetwork, batch_size: int = 256) -> None:
        self.network = network.eval()
        self.batch_size = batch_size

    def score_batch(self, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states)
        if states.ndim != 4 or states.shape[-1] < 6 or states.shape[-1] % 3:
            raise ValueError(f"the instruction score needs >= 2 stacked RGB frames (B, H, W, 3k), got {states.shape}")
        pairs = np.ascontiguousarray(states[..., -6:].transpose(0, 3, 1, 2))
        device = next(self.network.parameters()).device
        with th.no_grad():
            return np.concatenate([
                self.network(th.as_tensor(pairs[i : i + self.batch_size], device=device)).cpu().numpy()
                for i in range(0, len(pairs), self.batch_size)
            ])


def make_instruction_score(path: str, batch_size: int = 256, device: str = "cpu") -> InstructionScore:
    """The score of a saved instruction network (the configs' ``dodont_instruction`` score)."""
    network, _ = load_instruction_network(path, device=device)
    return InstructionScore(network, batch_size=batch_size)
