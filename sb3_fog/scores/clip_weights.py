"""Where CLIP weights come from, and what to say when they cannot be loaded.

open_clip reads ``pretrained`` as a tag to download (``"openai"``) or as a checkpoint file, and
``model_name="local-dir:/path"`` as a folder of a downloaded model. The advice differs for each: a
missing file is a path to check, not a tag to download, and a misspelt tag is not a download that
failed (it is told apart before open_clip would try the network).
"""

from __future__ import annotations

import os
from pathlib import Path

from sb3_fog.extras import require

LOCAL_DIR = "local-dir:"
HF_HUB = "hf-hub:"
_EXAMPLE_TAG = "openai"
_LOCAL_FILES = "open_clip_config.json and the weights (open_clip_pytorch_model.bin or open_clip_model.safetensors)"


def weights_source(model_name: str, pretrained: str | None) -> str:
    """``"local-dir"`` (a folder), ``"file"`` (``pretrained`` is a checkpoint path), ``"tag"`` or ``"random"`` (None)."""
    if model_name.startswith(LOCAL_DIR):
        return "local-dir"
    if pretrained is None:
        return "random"
    looks_like_path = bool(Path(pretrained).suffix) or os.sep in pretrained or "/" in pretrained
    return "file" if looks_like_path or Path(pretrained).exists() else "tag"


def known_tags(model_name: str) -> list[str] | None:
    """open_clip's pretrained tags of ``model_name``; ``None`` where it keeps no list (hf-hub models)."""
    if model_name.startswith(HF_HUB):
        return None
    open_clip = require("open_clip", "CLIP scores")

    return list(open_clip.list_pretrained_tags_by_model(model_name))


def unknown_tag_problem(model_name: str, pretrained: str) -> str | None:
    """What is wrong with a tag that open_clip does not know for ``model_name`` (``None``: it knows it)."""
    tags = known_tags(model_name)
    if tags is None or pretrained in tags:
        return None
    if not tags:
        open_clip = require("open_clip", "CLIP scores")

        if model_name not in open_clip.list_models():
            return f"model_name={model_name!r} is not an open_clip model (open_clip.list_models() lists them)"
        return f"open_clip has no pretrained tags for {model_name!r}: give a checkpoint file or a local-dir: folder"
    return f"pretrained={pretrained!r} is not a pretrained tag of {model_name!r}; its tags: {', '.join(tags)}"


def _download_steps(model_name: str, tag: str) -> str:
    return (
        "  - on a machine with internet: python -c \"import open_clip; open_clip.create_model("
        f"'{model_name}', pretrained='{tag}', cache_dir='clip-cache')\"\n"
        f"    copy clip-cache/ over and pass cache_dir='clip-cache' (the same model name and tag {tag!r})"
    )


def _ways(model_name: str, tag: str) -> str:
    """The three ways to provide weights: download by tag, a checkpoint file, a local folder."""
    return "\n".join((
        _download_steps(model_name, tag),
        f"  - or pass pretrained='/path/to/weights.pt' (an open_clip checkpoint file for {model_name!r})",
        f"  - or pass model_name='local-dir:/path/to/folder', a folder holding {_LOCAL_FILES}",
    ))


def weights_help(model_name: str, pretrained: str | None, error: Exception | None = None) -> str:
    """The message of :class:`~sb3_fog.scores.clip.CLIPWeightsError`: what was asked for, as what it
    was read (folder, file or tag), why it failed and the ways to provide the weights.

    :param model_name: the open_clip model name or ``local-dir:`` folder.
    :param pretrained: the tag or checkpoint file.
    :param error: what loading raised (``None``: a tag that open_clip does not know, found before loading).
    """
    source = weights_source(model_name, pretrained)
    cause = f" ({type(error).__name__}: {error})" if error is not None else ""
    if source == "local-dir":
        folder = model_name[len(LOCAL_DIR) :]
        state = "does not exist" if not Path(folder).is_dir() else f"must hold {_LOCAL_FILES}"
        return f"model_name={model_name!r} is a local folder, which {state}{cause}\n{_ways('ViT-L-14', _EXAMPLE_TAG)}"
    if source == "file":
        state = "there is no such file" if not Path(str(pretrained)).is_file() else "it could not be read as a checkpoint"
        return (
            f"pretrained={pretrained!r} is read as a checkpoint file path (not a tag to download): {state}{cause}; "
            f"check the path (relative to the working directory), or provide the weights another way:\n"
            f"{_ways(model_name, _EXAMPLE_TAG)}"
        )
    problem = unknown_tag_problem(model_name, str(pretrained))
    if problem is not None:
        tags = known_tags(model_name) or [_EXAMPLE_TAG]
        return f"{problem}{cause}\n{_ways(model_name if tags != [_EXAMPLE_TAG] else 'ViT-L-14', tags[0])}"
    return (
        f"could not load open_clip model {model_name!r} with its pretrained tag {pretrained!r}{cause}\n"
        "CLIP weights are downloaded from the internet the first time; on a machine without it, provide them:\n"
        f"{_ways(model_name, str(pretrained))}"
    )
