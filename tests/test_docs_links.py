"""Every relative link and image of README.md, docs/ and models/ is a file the repository tracks.

A file that exists here but is not committed (ignored by a ``.gitignore`` pattern, say) renders on
this checkout and is broken on every clone and on the repository's web page: the README's headline
image was such a file. So the test asks git, not the file system.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path
from urllib.parse import unquote

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The documents a reader opens from the repository's page.
DOCUMENTS = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md"), *(ROOT / "models").glob("**/*.md")])
#: ``[text](target)`` and ``![alt](target)`` (a target may carry a "title"), and HTML ``src=`` / ``href=``.
MARKDOWN_LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HTML_LINK = re.compile(r"""(?:src|href)=["']([^"']+)["']""")
FENCE = re.compile(r"^```.*?^```", flags=re.S | re.M)


def git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout


@pytest.fixture(scope="module")
def tracked() -> set[str]:
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout (an sdist or a copy): nothing says which files are tracked")
    return set(git("ls-files", "-z").split("\0")) - {""}


def relative_targets(document: Path) -> list[str]:
    """The relative link and image targets of a document (code blocks, URLs and in-page anchors left out)."""
    text = FENCE.sub("", document.read_text(encoding="utf-8"))
    text = re.sub(r"`[^`\n]*`", "", text)  # inline code is not a link
    targets = MARKDOWN_LINK.findall(text) + HTML_LINK.findall(text)
    return [target for target in targets if not re.match(r"^(?:[a-z][a-z0-9+.-]*:|#|//)", target, flags=re.I)]


def repository_path(document: Path, target: str) -> str:
    """``target`` (relative to ``document``'s folder, fragment and query dropped) as a path in the repository."""
    path = unquote(target.split("#", 1)[0].split("?", 1)[0])
    return (document.parent / path).resolve().relative_to(ROOT).as_posix()


def test_the_documents_have_links():
    assert ROOT / "README.md" in DOCUMENTS and ROOT / "models" / "README.md" in DOCUMENTS
    assert "docs/halfcheetah_skills.png" in relative_targets(ROOT / "README.md")


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda path: path.relative_to(ROOT).as_posix())
def test_every_relative_link_and_image_is_a_tracked_file(document, tracked):
    missing = []
    for target in relative_targets(document):
        path = repository_path(document, target)
        is_folder = any(name.startswith(path.rstrip("/") + "/") for name in tracked)
        if path not in tracked and not is_folder:
            missing.append(f"{target} ({path})")
    assert not missing, f"{document.relative_to(ROOT)} links to files no clone has: {missing}"


def test_no_linked_file_is_ignored(tracked):
    """The cause of the broken headline image: an unanchored ``.gitignore`` pattern for the demo's output."""
    linked = sorted({repository_path(document, target) for document in DOCUMENTS for target in relative_targets(document)})
    # --no-index: ask the patterns, tracked or not (an ignored file that is tracked was force-added once
    # and is one `git rm --cached` from disappearing again)
    result = subprocess.run(["git", "check-ignore", "--no-index", "--stdin"], cwd=ROOT, input="\n".join(linked),
                            capture_output=True, text=True)
    assert result.stdout.split() == [], f"ignored by .gitignore: {result.stdout.split()}"


def test_the_demo_output_stays_ignored_in_the_folder_it_runs_from():
    if not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    result = subprocess.run(["git", "check-ignore", "--no-index", "halfcheetah_skills.png", "demo_skills.png"],
                            cwd=ROOT, capture_output=True, text=True)
    assert result.stdout.split() == ["halfcheetah_skills.png", "demo_skills.png"]


#: A file name a config's comment cites: a path, or a bare document name such as RESULTS.md.
CITED = re.compile(r"(?<![\w./-])((?:\.\./|[\w-]+/)*[\w.-]+\.(?:md|py|yaml))\b")
#: The repository's top-level folders: a cited path that starts with one is a path from the root.
TOP_LEVEL = ("benchmarks/", "configs/", "docs/", "models/", "notebooks/", "sb3_fog/", "tests/")


def test_configs_cite_only_files_the_repository_has(tracked):
    """A config's comments point readers at files (docs, results, code): each must be in the repository,
    not in notes outside it (three configs cited a DESIGN.md that no clone has)."""
    names = {Path(name).name for name in tracked}
    missing = []
    for config in sorted((ROOT / "configs").glob("**/*.yaml")):
        comments = "\n".join(line.split("#", 1)[1] for line in config.read_text(encoding="utf-8").splitlines() if "#" in line)
        for cited in CITED.findall(comments):
            if cited.startswith(TOP_LEVEL):
                found = cited in tracked
            elif cited.startswith("../"):
                found = repository_path(config, cited) in tracked
            elif cited.startswith("sweeps/"):
                found = f"configs/{cited}" in tracked  # the configs' own short form
            elif "/" not in cited and cited.endswith(".md"):
                found = cited in names  # "RESULTS.md", short for benchmarks/RESULTS.md
            else:
                continue  # a file a run writes (config.yaml, runs/...)
            if not found:
                missing.append(f"{config.relative_to(ROOT)}: {cited}")
    assert not missing, f"configs cite files the repository does not have: {missing}"
