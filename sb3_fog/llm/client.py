"""Ask Anthropic's or OpenAI's model through the providers' official SDKs."""

from __future__ import annotations

import os

from sb3_fog.extras import MissingExtra

DEFAULT_MODELS = {"anthropic": "claude-sonnet-4-5", "openai": "gpt-4.1"}
KEY_VARIABLES = {"anthropic": "ANTHROPIC_API_KEY", "openai": "OPENAI_API_KEY"}


class LLMError(RuntimeError):
    """The provider could not be asked (no key, no SDK, an API error)."""


def complete(
    prompt: str,
    provider: str = "anthropic",
    model: str | None = None,
    max_tokens: int = 2048,
    base_url: str | None = None,
    api_key: str | None = None,
    timeout: float = 120.0,
) -> str:
    """Send one user message and return the text of the answer.

    The key comes from ``api_key`` or the provider's variable (``ANTHROPIC_API_KEY`` /
    ``OPENAI_API_KEY``); ``base_url`` (or the SDKs' ``ANTHROPIC_BASE_URL`` / ``OPENAI_BASE_URL``)
    points at another endpoint, e.g. a proxy.

    :param prompt: the user message.
    :param provider: ``"anthropic"`` or ``"openai"``.
    :param model: the model name; defaults to :data:`DEFAULT_MODELS`.
    :param max_tokens: the answer's length limit.
    :param base_url: the API endpoint.
    :param api_key: the key (else read from the environment).
    :param timeout: seconds per request.
    """
    if provider not in DEFAULT_MODELS:
        raise ValueError(f"provider must be one of {sorted(DEFAULT_MODELS)}, got {provider!r}")
    api_key = api_key or os.environ.get(KEY_VARIABLES[provider])
    if not api_key:
        raise LLMError(f"no API key: set {KEY_VARIABLES[provider]} (or pass api_key=...)")
    model = model or DEFAULT_MODELS[provider]
    try:
        if provider == "anthropic":
            import anthropic

            client = anthropic.Anthropic(api_key=api_key, base_url=base_url, timeout=timeout, max_retries=1)
            message = client.messages.create(model=model, max_tokens=max_tokens, messages=[{"role": "user", "content": prompt}])
            return "".join(block.text for block in message.content if block.type == "text")
        import openai

        client = openai.OpenAI(api_key=api_key, base_url=base_url, timeout=timeout, max_retries=1)
        completion = client.chat.completions.create(
            model=model, max_tokens=max_tokens, messages=[{"role": "user", "content": prompt}]
        )
        return completion.choices[0].message.content or ""
    except ImportError as error:
        raise LLMError(str(MissingExtra(f"Requests to {provider}", provider))) from error
    except Exception as error:
        raise LLMError(f"{provider} request to model {model!r} failed: {type(error).__name__}: {error}") from error
