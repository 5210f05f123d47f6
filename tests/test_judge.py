"""The human-judge kit: export a blind study, serve it to hostile clients, click in headless Chromium, tally."""

import functools
import http.client
import io
import json
import shutil
import socket
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import tiny_fog
from PIL import Image, ImageSequence

import sb3_fog.judge.export
from sb3_fog import FoGWrapper
from sb3_fog.judge import AnswerLog, export_questionnaire, serve_questionnaire, tally
from sb3_fog.judge.__main__ import main
from sb3_fog.judge.export import pad_gif
from sb3_fog.judge.server import MAX_BODY_BYTES

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
N_PAIRS = 3


def render_env():
    return gym.make("sb3_fog/HalfCheetah-v0", render_mode="rgb_array", max_episode_steps=6, width=64, height=48)


@pytest.fixture(scope="module")
def models():
    # two names that reduce to the same file name ("fog_0.gif") in a naive export
    return {name: tiny_fog(FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=2), seed=index)
            for index, name in enumerate(("FoG", "fog"))}


@pytest.fixture(scope="module")
def study(models, tmp_path_factory):
    return export_questionnaire(models, render_env, tmp_path_factory.mktemp("study"), "twisted", n_pairs=N_PAIRS, seed=0)


@pytest.fixture
def served(study, tmp_path):
    """The study (a fresh copy: answers of one test do not reach another) on 127.0.0.1."""
    folder = tmp_path / "study"
    shutil.copytree(study.folder, folder)
    server, url = serve_questionnaire(folder)
    yield folder, server.server_address[1]
    server.shutdown()
    server.server_close()


def exchange(port, method, path, body=None, headers=None):
    """The status, headers and body of one request to 127.0.0.1 (10 s at most)."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        connection.request(method, path, body=body, headers=headers or {})
        response = connection.getresponse()
        return response.status, response.headers, response.read()
    finally:
        connection.close()


def request(port, method, path, body=None, headers=None):
    status, _, content = exchange(port, method, path, body, headers)
    return status, content


def post(port, answer, content_type="application/json"):
    body = answer if isinstance(answer, bytes) else json.dumps(answer).encode()
    return request(port, "POST", "/answer", body, {"Content-Type": content_type})[0]


def raw(port, data: bytes, close_write: bool = False) -> bytes:
    """Send raw bytes and read what comes back (for requests http.client will not make)."""
    with socket.create_connection(("127.0.0.1", port), timeout=10) as connection:
        connection.sendall(data)
        if close_write:
            connection.shutdown(socket.SHUT_WR)
        chunks = []
        while chunk := connection.recv(65536):
            chunks.append(chunk)
    return b"".join(chunks)


def stored(folder):
    path = folder / "answers.jsonl"
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def test_export_names_media_so_that_they_reveal_nothing_and_never_collide(study):
    key = json.loads((study.folder / "pairs.json").read_text())
    assert key["models"] == ["FoG", "fog"] and len(key["pairs"]) == N_PAIRS
    media = [pair[side] for pair in key["pairs"] for side in ("left", "right")]
    assert len(set(media)) == 2 * N_PAIRS  # FoG's and fog's videos do not overwrite each other
    for pair in key["pairs"]:
        assert {pair["left_model"], pair["right_model"]} == {"FoG", "fog"} and pair["left"] != pair["right"]
    for name in media:
        assert "fog" not in name.lower() and name.startswith("media/") and name.endswith(".gif")
        assert (study.folder / "public" / name).stat().st_size > 0
    # what is meant for participants holds no key and no model name
    assert sorted(path.name for path in (study.folder / "public").iterdir()) == ["index.html", "media"]
    page = study.page.read_text()
    assert "Which video is more twisted?" in page and "fog" not in page.lower()


def test_the_server_serves_the_page_and_media_only(served, study):
    folder, port = served
    status, page = request(port, "GET", "/")
    assert status == 200 and b"Which video is more twisted?" in page
    assert request(port, "GET", "/index.html")[0] == 200
    status, gif = request(port, "GET", f"/{study.pairs[0]['left']}?x=1")
    assert status == 200 and gif.startswith(b"GIF8")
    post(port, {"pair": 0, "choice": "left"})
    for path in ("/pairs.json", "/answers.jsonl", "/videos/", "/media/", "/media", "/public/index.html", "/..%2fpairs.json",
                 "/../pairs.json", "/%2e%2e/pairs.json", "/media/../../pairs.json", "/public/media/", "//pairs.json"):
        status, body = request(port, "GET", path)
        assert status == 404, path
        assert b"twisted" not in body and b"FoG" not in body and b"left_model" not in body, path
    assert request(port, "POST", "/pairs.json", b"{}", {"Content-Type": "application/json"})[0] == 404


class QuietStaticHandler(SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002
        pass


@contextmanager
def static_server(public):
    """Python's own static server (``python -m http.server``) on ``public``, at 127.0.0.1 on a free port."""
    server = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(QuietStaticHandler, directory=str(public)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield server.server_address[1]
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


def media_files(public):
    return sorted(path for path in (public / "media").iterdir() if path.suffix == ".gif")


def frames(data):
    return [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(Image.open(io.BytesIO(data)))]


def same_frames(data, other):
    ours, theirs = frames(data), frames(other)
    return len(ours) == len(theirs) > 1 and all(np.array_equal(a, b) for a, b in zip(ours, theirs))


def test_a_static_server_on_public_lists_no_folder(study):
    public = study.folder / "public"
    names = [path.name for path in media_files(public)]
    assert len(names) == 2 * N_PAIRS
    folders = ["/" + path.relative_to(public).as_posix() for path in public.rglob("*") if path.is_dir()]
    assert folders == ["/media"]
    with static_server(public) as port:
        status, page = request(port, "GET", "/")
        assert status == 200 and page == study.page.read_bytes()  # the page, which shows the media in pairs
        for folder in folders:
            assert request(port, "GET", folder)[0] == 301  # to folder + "/"
            for path in (f"{folder}/", f"{folder}/?C=M;O=A"):
                status, body = request(port, "GET", path)
                assert status == 200 and b"Directory listing" not in body and b".gif" not in body, path
                assert not any(name.encode() in body for name in names), path


def test_a_static_server_on_public_gives_all_media_one_date_and_one_size(study):
    public = study.folder / "public"
    files = media_files(public)
    assert {f"media/{path.name}" for path in files} == {pair[side] for pair in study.pairs for side in ("left", "right")}
    assert len({path.stat().st_mtime_ns for path in files}) == 1
    assert len({path.stat().st_size for path in files}) == 1
    with static_server(public) as port:
        seen = set()
        for path in files:
            for method in ("HEAD", "GET"):
                status, headers, body = exchange(port, method, f"/media/{path.name}")
                assert status == 200, (method, path.name)
                seen.add((headers["Last-Modified"], headers["Content-Length"], headers.get("ETag")))
            assert body == path.read_bytes() and len(frames(body)) > 1  # still an animated GIF
    assert len(seen) == 1, seen


def fake_video(written, n_frames, model, env_source, skills, path, **kwargs):
    """Writes a GIF whose size gives its model away (``n_frames[id(model)]`` frames) and notes the call."""
    noise = np.random.default_rng(len(written)).integers(0, 256, (n_frames[id(model)], 8, 8, 3), dtype=np.uint8)
    first, *rest = [Image.fromarray(frame) for frame in noise]
    first.save(path, save_all=True, append_images=rest, duration=40, loop=0)
    written.append((model, Path(path), kwargs["seed"], Path(path).read_bytes()))
    return Path(path)


def test_the_export_writes_both_models_media_in_a_random_order_and_makes_them_alike(models, tmp_path, monkeypatch):
    written = []
    n_frames = {id(model): 2 + 3 * index for index, model in enumerate(models.values())}
    monkeypatch.setattr(sb3_fog.judge.export, "record_skill_video", functools.partial(fake_video, written, n_frames))
    n_pairs = 8
    study = export_questionnaire(models, render_env, tmp_path / "study", "twisted", n_pairs=n_pairs, seed=0)
    public = study.folder / "public"
    files = media_files(public)
    assert len({len(original) for *_, original in written}) == 2  # as written, the sizes told the models apart
    # one time (access and modification) and one size; nothing has been read since the export
    assert len({(path.stat().st_mtime_ns, path.stat().st_atime_ns, path.stat().st_size) for path in files}) == 1
    names = {id(model): name for name, model in models.items()}
    order = [names[id(model)] for model, *_ in written]
    runs = 1 + sum(a != b for a, b in zip(order, order[1:]))
    assert sorted(order) == sorted([*models] * n_pairs)
    assert runs > 2, order  # not one model's videos, then the other's
    # the key still says which model each file shows, and each model's episodes are seeded as before
    model_of = {pair[side]: pair[f"{side}_model"] for pair in study.pairs for side in ("left", "right")}
    for model, path, _, original in written:
        assert model_of[path.relative_to(public).as_posix()] == names[id(model)]
        assert same_frames(path.read_bytes(), original)  # the padding changed no frame
    for name in models:
        assert sorted(seed for model, _, seed, _ in written if names[id(model)] == name) == list(range(n_pairs))


def test_pad_gif_reaches_every_size_and_keeps_the_frames():
    noise = np.random.default_rng(0).integers(0, 256, (3, 6, 6, 3), dtype=np.uint8)
    buffer = io.BytesIO()
    first, *rest = [Image.fromarray(frame) for frame in noise]
    first.save(buffer, format="GIF", save_all=True, append_images=rest, duration=40, loop=0)
    data = buffer.getvalue()
    for extra in range(5, 700):
        padded = pad_gif(data, len(data) + extra)
        assert len(padded) == len(data) + extra
        assert same_frames(padded, data), extra
    for extra in range(5):
        with pytest.raises(ValueError, match="at least"):
            pad_gif(data, len(data) + extra)
    with pytest.raises(ValueError, match="not a GIF"):
        pad_gif(b"\x89PNG\r\n\x1a\n;", 100)


HOSTILE_ANSWERS = [
    {"pair": 999, "choice": "left"},
    {"pair": -1, "choice": "left"},
    {"pair": True, "choice": "left"},
    {"pair": "0", "choice": "left"},
    {"pair": 0.0, "choice": "left"},
    {"pair": 0, "choice": "up"},
    {"pair": 0},
    {"pair": 0, "choice": "left", "model": "FoG"},
    {"pair": 0, "choice": "left", "participant": "x" * 101},
    {"pair": 0, "choice": "left", "participant": ["a"]},
    [{"pair": 0, "choice": "left"}],
    0,
    "left",
    None,
]


def test_hostile_answers_get_a_clear_4xx_and_are_never_stored(served):
    folder, port = served
    for answer in HOSTILE_ANSWERS:
        assert post(port, answer) == 400, answer
    for body in (b"{", b"\xff\xfe{}", b'{"pair": NaN, "choice": "left"}', b""):
        assert post(port, body) == 400, body
    assert post(port, {"pair": 0, "choice": "left"}, content_type="text/plain") == 415  # e.g. a form of another site
    status, body = request(port, "POST", "/answer", json.dumps({"pair": 999, "choice": "left"}),
                           {"Content-Type": "application/json"})
    assert status == 400 and "pair" in json.loads(body)["error"]
    # no length, a chunked body, a huge declared length (refused before reading), a body cut short
    assert b" 411 " in raw(port, b"POST /answer HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n\r\n")
    chunked = b"POST /answer HTTP/1.1\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n"
    assert b" 411 " in raw(port, chunked)
    start = time.monotonic()
    huge = b"POST /answer HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: 60000000\r\n\r\n{"
    assert b" 413 " in raw(port, huge) and time.monotonic() - start < 5
    short = b"POST /answer HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{\"pair\": 0}"
    assert b" 400 " in raw(port, short, close_write=True)
    big = {"pair": 0, "choice": "left", "participant": "a", "time": "x" * MAX_BODY_BYTES}
    assert post(port, json.dumps(big).encode()) == 413
    assert stored(folder) == []
    assert post(port, {"pair": N_PAIRS - 1, "choice": "right", "participant": "p", "time": "t"}) == 204
    assert stored(folder) == [{"pair": N_PAIRS - 1, "choice": "right", "participant": "p", "time": "t"}]
    assert tally(folder)["answers"] == 1


def test_a_burst_of_concurrent_answers_loses_none_and_a_stalled_client_blocks_no_one(served):
    folder, port = served
    stalled = socket.create_connection(("127.0.0.1", port), timeout=10)
    stalled.sendall(b"POST /answer HTTP/1.1\r\nContent-Type: application/json\r\nContent-Length: 50\r\n\r\n{")
    answers = [{"pair": index % N_PAIRS, "choice": "left", "participant": f"p{index}"} for index in range(50)]
    with ThreadPoolExecutor(max_workers=50) as pool:
        statuses = list(pool.map(lambda answer: post(port, answer), answers))
    stalled.close()
    assert statuses == [204] * 50
    assert sorted(row["participant"] for row in stored(folder)) == sorted(answer["participant"] for answer in answers)
    assert tally(folder)["answers"] == 50


def test_tally_skips_and_counts_invalid_lines(study, tmp_path):
    answers = tmp_path / "answers.jsonl"
    left_model = study.pairs[0]["left_model"]
    other = "fog" if left_model == "FoG" else "FoG"
    rows = [{"pair": 0, "choice": "left", "participant": "a"}, {"pair": 0, "choice": "right", "participant": "b"},
            {"pair": 0, "choice": "left", "participant": "b"}]
    junk = ['{"pair": 999, "choice": "left"}', '{"pair": -1, "choice": "left"}', '{"pair": true, "choice": "left"}',
            "[1, 2]", "42", "not json", '{"pair": 0, "choi', "[" * 5000 + "]" * 5000, "1" * 5000]
    answers.write_text("\n".join([json.dumps(rows[0]), *junk[:3], json.dumps(rows[1]), *junk[3:], json.dumps(rows[2])]))
    result = tally(study.folder, answers)
    assert result["answers"] == 3 and result["chosen"][left_model] == 2 and result["chosen"][other] == 1
    assert result["per_participant"]["b"] == {left_model: 1, other: 1}
    assert result["invalid"] == len(junk) and result["invalid_lines"] == [2, 3, 4, 6, 7, 8, 9, 10, 11]


def test_an_answer_after_a_line_cut_by_a_crash_is_kept(study, tmp_path):
    path = tmp_path / "answers.jsonl"
    path.write_text('{"pair": 0, "choice": "left"}\n{"pair": 1, "cho')  # the server died mid-line
    threads = [threading.Thread(target=AnswerLog(path).append, args=({"pair": 1, "choice": "right"},)) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    result = tally(study.folder, path)
    assert result["answers"] == 3 and result["invalid"] == 1


def test_the_command_line_tallies_and_refuses_an_old_unblind_study(study, tmp_path, capsys):
    assert main(["tally", str(study.folder)]) == 0
    assert json.loads(capsys.readouterr().out)["answers"] == 0
    old = tmp_path / "old"  # the layout before public/: media named after the models, the key beside the page
    (old / "videos").mkdir(parents=True)
    (old / "index.html").write_text("<html>")
    shutil.copy(study.folder / "pairs.json", old / "pairs.json")
    with pytest.raises(SystemExit) as exit_info:
        main(["serve", str(old), "--port", "0"])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "export it again" in err and "Traceback" not in err
    (old / "answers.jsonl").write_text('{"pair": 0, "choice": "left", "participant": "a"}\n')
    assert main(["tally", str(old)]) == 0  # its answers still count
    assert json.loads(capsys.readouterr().out)["answers"] == 1


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (apt-get install chromium)")
def test_a_click_in_headless_chromium_is_recorded_and_tallied(served, study):
    playwright = pytest.importorskip("playwright.sync_api")
    folder, port = served
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--no-first-run"])
        page = browser.new_page()
        page.goto(f"http://127.0.0.1:{port}/index.html")
        page.click("#pair-1-right")
        page.wait_for_function("document.getElementById('status').textContent === 'saved'", timeout=10_000)
        browser.close()
    result = tally(folder)
    assert result["answers"] == 1
    assert result["chosen"][study.pairs[1]["right_model"]] == 1
