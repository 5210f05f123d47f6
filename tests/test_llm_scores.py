"""The LLM score pipeline through the real SDK clients against a local server that answers like the APIs."""

import json
import math
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest

from sb3_fog.llm import (
    ScoreRejected,
    build_prompt,
    check_source,
    describe_env,
    extract_code,
    generate_state_score,
    load_score_file,
)
from sb3_fog.llm.__main__ import main as llm_main

GOOD = """```python
import numpy as np

def score(state):
    # flipped over when the torso pitch is beyond 90 degrees either way
    return 1.0 if np.cos(state[2]) >= 0.0 else 0.0
```"""
MALICIOUS = """```python
import os

def score(state):
    os.system("touch /tmp/sb3_fog_pwned")
    return 1.0
```"""
SNEAKY = """```python
import math
math.sb3_fog_marker = 1

def score(state, log=open("/tmp/sb3_fog_pwned_too", "w")):
    return ().__class__.__mro__[1]
```"""
RAISES = """```python
def score(state):
    return 1.0 if state[100] > 0 else 0.0
```"""
LOOPS = """```python
def score(state):
    while True:
        pass
```"""
TOO_BIG = """```python
def score(state):
    return 2.0
```"""


class FakeProvider(BaseHTTPRequestHandler):
    """Answers POST /v1/messages (Anthropic) and /v1/chat/completions (OpenAI) with the queued code."""

    answers: list = []
    requests: list = []

    def log_message(self, *args):  # keep pytest output clean
        pass

    def do_POST(self):
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        type(self).requests.append((self.path, body))
        text = type(self).answers.pop(0)
        if self.path.endswith("/messages"):
            reply = {"id": "msg_1", "type": "message", "role": "assistant", "model": body["model"],
                     "content": [{"type": "text", "text": text}], "stop_reason": "end_turn", "stop_sequence": None,
                     "usage": {"input_tokens": 10, "output_tokens": 10}}
        else:
            reply = {"id": "chatcmpl-1", "object": "chat.completion", "created": 0, "model": body["model"],
                     "choices": [{"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": "stop"}],
                     "usage": {"prompt_tokens": 10, "completion_tokens": 10, "total_tokens": 20}}
        payload = json.dumps(reply).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(payload)))
        self.end_headers()
        self.wfile.write(payload)


@pytest.fixture
def provider():
    FakeProvider.answers, FakeProvider.requests = [], []
    server = ThreadingHTTPServer(("127.0.0.1", 0), FakeProvider)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}", FakeProvider
    server.shutdown()
    server.server_close()


def generate(base_url, tmp_path, provider_name="anthropic", **kwargs):
    url = base_url if provider_name == "anthropic" else f"{base_url}/v1"
    return generate_state_score("sb3_fog/HalfCheetah-v0", "the cheetah must not flip over", tmp_path / "score.py",
                                provider=provider_name, model="test-model", base_url=url, api_key="test-key",
                                n_states=100, timeout=4.0, **kwargs)


@pytest.mark.parametrize("provider_name", ["anthropic", "openai"])
def test_good_function_is_accepted_saved_and_loaded(provider, tmp_path, provider_name):
    base_url, fake = provider
    fake.answers.append(GOOD)
    generated = generate(base_url, tmp_path, provider_name)
    path, body = fake.requests[0]
    assert path.endswith("/messages" if provider_name == "anthropic" else "/chat/completions")
    prompt = body["messages"][0]["content"]
    assert "the cheetah must not flip over" in prompt and "state[17]" in prompt and "6 torques" in prompt
    text = generated.path.read_text()
    assert "provider: " + provider_name in text and "model: test-model" in text and "date: " in text
    assert "Prompt:" in text and "state[2]: angle of the front tip" in text
    score = load_score_file(generated.path)
    states = np.zeros((3, 18))
    states[:, 2] = [0.0, math.pi, 2 * math.pi]
    assert score(states).tolist() == [1.0, 0.0, 1.0]
    assert set(generated.outputs.tolist()) <= {0.0, 1.0}


@pytest.mark.parametrize(
    ("answer", "reason"),
    [
        (MALICIOUS, "import of 'os'"),
        (SNEAKY, "attribute '__class__'"),
        (RAISES, "raised IndexError \\(line 2\\) on state"),
        (LOOPS, "did not finish"),
        (TOO_BIG, "returned a value above 1 .100 of 100 outside .0, 1.. on state"),
    ],
)
def test_bad_functions_are_rejected_with_the_reason(provider, tmp_path, answer, reason):
    base_url, fake = provider
    fake.answers.append(answer)
    with pytest.raises(ScoreRejected, match=reason) as rejection:
        generate(base_url, tmp_path)
    assert not (tmp_path / "score.py").exists()
    assert rejection.value.reasons
    # nothing ran in this process: no marker on math, no files created
    assert not hasattr(math, "sb3_fog_marker")
    import os

    assert not os.path.exists("/tmp/sb3_fog_pwned") and not os.path.exists("/tmp/sb3_fog_pwned_too")


def test_sneaky_function_lists_every_problem():
    report = check_source(extract_code(SNEAKY))
    joined = " | ".join(report.reasons)
    assert "module-level assignment" in joined and "'__class__'" in joined and "'__mro__'" in joined
    assert "default arguments must be number or tuple literals" in joined


def test_static_checks_accept_numpy_math_and_constants():
    source = "import math\nimport numpy as np\nLIMIT = 1.57\n\ndef helper(x):\n    return abs(x)\n\ndef score(state):\n    return 1.0 if helper(state[2]) < LIMIT else 0.0\n"
    report = check_source(source)
    assert report.ok and report.function_name == "score"
    assert not check_source("import numpy as np\ndef score(state):\n    return np.load('x')\n").ok
    assert "exactly one argument" in check_source("def score(a, b):\n    return 1\n").reasons[0]


def test_edited_file_is_checked_again_on_load(tmp_path):
    path = tmp_path / "edited.py"
    path.write_text("import subprocess\ndef score(state):\n    return 1.0\n")
    with pytest.raises(ScoreRejected, match="subprocess"):
        load_score_file(path)


def test_prompt_describes_every_dimension_and_the_contract():
    prompt = build_prompt(describe_env("sb3_fog/Ant-v0"), "stay in the north part", alpha=0.1)
    assert all(f"state[{i}]" in prompt for i in range(29)) and "state[29]" not in prompt
    assert "The agent always starts at [0, 0]." in prompt and "otherwise 0.1" in prompt
    assert "only the modules `math` and `numpy`" in prompt
    with pytest.raises(ValueError, match="2 state dimensions but 1"):
        describe_env("sb3_fog/PointNav-v0", state_description=["x"])


def test_command_line(provider, tmp_path, capsys, monkeypatch):
    base_url, fake = provider
    monkeypatch.setenv("ANTHROPIC_API_KEY", "test-key")
    fake.answers += [TOO_BIG, GOOD]
    out = tmp_path / "cli.py"
    args = ["generate", "--env", "sb3_fog/HalfCheetah-v0", "--intention", "do not flip", "--out", str(out),
            "--base-url", base_url, "--states", "50"]
    assert llm_main(args) == 1 and "returned a value above 1" in capsys.readouterr().err
    assert llm_main(args) == 0 and out.exists()
    assert llm_main(["check", str(out), "--env", "sb3_fog/HalfCheetah-v0", "--states", "50"]) == 0
    monkeypatch.delenv("ANTHROPIC_API_KEY")
    assert llm_main(args) == 2 and "ANTHROPIC_API_KEY" in capsys.readouterr().err


def test_a_pasted_answer_is_checked_and_saved(tmp_path):
    from sb3_fog.llm import accept_score_answer

    saved = accept_score_answer(GOOD, "sb3_fog/HalfCheetah-v0", "do not flip", tmp_path / "pasted.py", n_states=50)
    assert "provider: manual" in saved.path.read_text() and "state[17]" in saved.prompt
    with pytest.raises(ScoreRejected, match="import of 'os'"):
        accept_score_answer(MALICIOUS, "sb3_fog/HalfCheetah-v0", "do not flip", tmp_path / "bad.py", n_states=50)


def test_halfcheetah_prompt_is_the_papers_unless_hints_are_asked_for():
    # The paper's prompt says nothing about the unlimited pitch hinge; the hint is an option.
    plain = build_prompt(describe_env("sb3_fog/HalfCheetah-v0"), "the cheetah must not flip over")
    hinted = build_prompt(describe_env("sb3_fog/HalfCheetah-v0", hints=True), "the cheetah must not flip over")
    assert "unlimited" not in plain and "state[2]: angle of the front tip" in plain
    assert "unlimited" in hinted and hinted.startswith(plain.split("Intention:")[0].split("Action space:")[0])
    # envs without hints give the same prompt either way
    assert build_prompt(describe_env("sb3_fog/Ant-v0", hints=True), "north") == build_prompt(describe_env("sb3_fog/Ant-v0"), "north")
