"""Generate tool descriptions with an OpenAI-compatible chat-completions endpoint.

Uses the paper's template prompt, "Describe the [feature] of [name] in a detailed and
scientific response:", once per wanted paragraph. Every answer is collected and checked
before anything is written, so a failure (time-out, HTTP error, malformed answer) leaves the
corpus unchanged. The API key is sent in the ``Authorization`` header only: it is never
printed, logged or put in an error message.

Configuration (options override the environment):

- base URL: ``--base-url`` / ``ATLA_MS_LLM_BASE_URL`` / ``OPENAI_BASE_URL`` (e.g. ``http://127.0.0.1:8000/v1``)
- model: ``--model`` / ``ATLA_MS_LLM_MODEL``
- API key: ``--api-key`` / ``ATLA_MS_LLM_API_KEY`` / ``OPENAI_API_KEY`` (optional for local servers)
"""

from __future__ import annotations

import json
import os
import re
import time
import urllib.error
import urllib.request
from dataclasses import dataclass

from atla_ms.language.authored import FEATURES
from atla_ms.language.corpus import LanguageError

PROMPT = "Describe the {feature} of {name} in a detailed and scientific response:"


class GeneratorError(LanguageError):
    """The endpoint could not give usable descriptions; the corpus was left unchanged."""


@dataclass(frozen=True)
class EndpointConfig:
    base_url: str
    model: str
    api_key: str | None = None
    timeout: float = 30.0
    retries: int = 3
    backoff: float = 0.5
    """Seconds before the first retry; doubled for each further one."""
    temperature: float = 0.9

    @classmethod
    def from_env(
        cls, base_url: str | None = None, model: str | None = None, api_key: str | None = None, **kwargs
    ) -> EndpointConfig:
        base_url = base_url or os.environ.get("ATLA_MS_LLM_BASE_URL") or os.environ.get("OPENAI_BASE_URL")
        model = model or os.environ.get("ATLA_MS_LLM_MODEL")
        api_key = api_key or os.environ.get("ATLA_MS_LLM_API_KEY") or os.environ.get("OPENAI_API_KEY")
        if not base_url:
            raise GeneratorError(
                "no endpoint: pass --base-url or set ATLA_MS_LLM_BASE_URL (an OpenAI-compatible API, e.g. http://127.0.0.1:8000/v1)"
            )
        if not model:
            raise GeneratorError("no model: pass --model or set ATLA_MS_LLM_MODEL")
        return cls(base_url.rstrip("/"), model, api_key, **kwargs)


def _clean(answer: str) -> str:
    return re.sub(r"\s+", " ", answer).strip()


def ask(config: EndpointConfig, prompt: str) -> str:
    """One chat completion; retries time-outs, connection errors, 429 and 5xx with back-off."""
    body = json.dumps(
        {"model": config.model, "messages": [{"role": "user", "content": prompt}], "temperature": config.temperature}
    ).encode()
    headers = {"Content-Type": "application/json"}
    if config.api_key:
        headers["Authorization"] = f"Bearer {config.api_key}"
    url = f"{config.base_url}/chat/completions"
    last = "no attempt made"
    for attempt in range(config.retries + 1):
        if attempt:
            time.sleep(config.backoff * 2 ** (attempt - 1))
        request = urllib.request.Request(url, data=body, headers=headers, method="POST")
        try:
            with urllib.request.urlopen(request, timeout=config.timeout) as response:
                raw = response.read()
        except urllib.error.HTTPError as exc:
            last = f"HTTP {exc.code} from {url}"
            if exc.code == 429 or exc.code >= 500:
                continue
            raise GeneratorError(f"{last}: check --base-url, --model and the API key") from None
        except (urllib.error.URLError, TimeoutError, OSError) as exc:
            reason = getattr(exc, "reason", exc)
            last = f"no answer from {url} ({'timed out' if 'timed out' in str(reason) else reason})"
            continue
        try:
            content = json.loads(raw)["choices"][0]["message"]["content"]
        except (json.JSONDecodeError, KeyError, IndexError, TypeError):
            raise GeneratorError(
                f"malformed answer from {url}: expected chat-completions JSON with choices[0].message.content"
            ) from None
        if not isinstance(content, str) or not _clean(content):
            raise GeneratorError(f"empty answer from {url}")
        return _clean(content)
    raise GeneratorError(f"{last}, after {config.retries + 1} attempts")


def generate_paragraphs(
    config: EndpointConfig, name: str, features: list[str], n: int, progress: bool = True
) -> dict[str, list[str]]:
    """``n`` answers per feature for the tool called ``name`` ("a hammer")."""
    from tqdm import tqdm

    unknown = [f for f in features if f not in FEATURES]
    if unknown:
        raise GeneratorError(f"unknown feature(s) {', '.join(unknown)}: use {', '.join(FEATURES)}")
    if n < 1:
        raise GeneratorError("--n must be at least 1")
    jobs = [(f, k) for f in features for k in range(n)]
    answers: dict[str, list[str]] = {f: [] for f in features}
    for feature, _ in tqdm(jobs, desc=f"describing {name}", unit="answer", disable=not progress):
        answers[feature].append(ask(config, PROMPT.format(feature=feature, name=name)))
    return answers
