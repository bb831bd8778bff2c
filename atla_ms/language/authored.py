"""The project's own facts about each tool, from which the built-in corpus is composed; the
facts themselves are data, in ``assets/language/facts.json``.

For each tool and each of the paper's four features (shape, geometry, common use, purpose)
there are five facts, written as verb phrases about the tool. Every pair of facts (ten per
feature) becomes one paragraph of one or two sentences through a feature-specific sentence
frame (:mod:`atla_ms.language.compose`), so the ten paragraphs of a feature differ both in
wording and in which details they mention, as ten answers of a language model to the
paper's prompt would.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

FEATURES = ("shape", "geometry", "common use", "purpose")
FACTS_FILE = Path(__file__).resolve().parents[2] / "assets" / "language" / "facts.json"
"""The project's own data (not a user's assets folder: ``$ATLA_MS_ASSETS`` does not move it)."""


@cache
def facts() -> dict[str, tuple[str, dict[str, tuple[str, ...]]]]:
    """tool -> (how the tool is named in a sentence, {feature: five facts}), read once."""
    data = json.loads(FACTS_FILE.read_text())
    if tuple(data["features"]) != FEATURES:
        raise ValueError(f"assets/language/facts.json has features {data['features']}, not {list(FEATURES)}")
    return {
        tool: (entry["name"], {feature: tuple(entry["facts"][feature]) for feature in FEATURES})
        for tool, entry in data["tools"].items()
    }
