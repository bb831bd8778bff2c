"""The description corpus: paragraphs per tool and feature, and the descriptions made of them.

As in the paper, a description joins one paragraph of a shape-type feature (shape or
geometry) and one of a use-type feature (common use or purpose), in either order: with ten
paragraphs per feature that is (10 + 10) x (10 + 10) x 2 = 800 descriptions per tool. Tools
can also carry free-form descriptions (an imported tool's ``--describe`` texts, or an
ablation's replacement sentences), each used as it is.

On disk, one JSON file per tool: ``assets/descriptions/<tool>.json`` for the built-in corpus,
``<user corpus dir>/<tool>.json`` for additions (``$ATLA_MS_CORPUS_DIR``, or the user data
dir). Description ids are stable: ``hammer/s3+p7`` is shape paragraph 3 followed by purpose
paragraph 7; ``hammer/t0`` is the first free-form description.
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from atla_ms.atomic import write_text_atomic
from atla_ms.errors import LanguageError
from atla_ms.language.authored import FEATURES, facts
from atla_ms.language.compose import compose_paragraphs
from atla_ms.paths import user_path
from atla_ms.tools.library import assets_dir

SHAPE_FEATURES = ("shape", "geometry")
USE_FEATURES = ("common use", "purpose")
CODES = {"shape": "s", "geometry": "g", "common use": "u", "purpose": "p"}


def builtin_corpus_dir() -> Path:
    return assets_dir() / "descriptions"


def user_corpus_dir() -> Path:
    return user_path("ATLA_MS_CORPUS_DIR", "data", "descriptions")


@dataclass(frozen=True)
class Description:
    id: str
    tool: str
    text: str


@dataclass(frozen=True)
class ToolText:
    """Everything written about one tool."""

    tool: str
    name: str
    """How the tool is named in a sentence ("a pair of scissors")."""
    paragraphs: dict[str, tuple[str, ...]] = field(default_factory=dict)
    free: tuple[str, ...] = ()

    def descriptions(self) -> list[Description]:
        out = []
        for shape_feature in SHAPE_FEATURES:
            for i, shape in enumerate(self.paragraphs.get(shape_feature, ())):
                for use_feature in USE_FEATURES:
                    for j, use in enumerate(self.paragraphs.get(use_feature, ())):
                        a, b = f"{CODES[shape_feature]}{i}", f"{CODES[use_feature]}{j}"
                        out.append(Description(f"{self.tool}/{a}+{b}", self.tool, f"{shape} {use}"))
                        out.append(Description(f"{self.tool}/{b}+{a}", self.tool, f"{use} {shape}"))
        out += [Description(f"{self.tool}/t{k}", self.tool, text) for k, text in enumerate(self.free)]
        return out

    def to_json(self) -> dict:
        return {
            "tool": self.tool,
            "name": self.name,
            "paragraphs": {f: list(p) for f, p in self.paragraphs.items()},
            "descriptions": list(self.free),
        }

    @classmethod
    def from_json(cls, data: dict, path: Path) -> ToolText:
        try:
            paragraphs = {f: tuple(str(p) for p in data.get("paragraphs", {}).get(f, ())) for f in FEATURES}
            unknown = set(data.get("paragraphs", {})) - set(FEATURES)
            if unknown:
                raise LanguageError(
                    f"{path}: unknown feature(s) {', '.join(sorted(unknown))}; use {', '.join(FEATURES)}"
                )
            return cls(
                str(data["tool"]),
                str(data.get("name", data["tool"])),
                {f: p for f, p in paragraphs.items() if p},
                tuple(str(t) for t in data.get("descriptions", ())),
            )
        except (KeyError, TypeError, AttributeError) as exc:
            raise LanguageError(f"{path} is not a corpus file ({exc}); fix or delete it") from exc

    def merged(self, other: ToolText) -> ToolText:
        paragraphs = dict(self.paragraphs)
        for f, p in other.paragraphs.items():
            paragraphs[f] = paragraphs.get(f, ()) + p
        return ToolText(self.tool, self.name, paragraphs, self.free + other.free)


class Corpus:
    """Descriptions of every tool; edits return new corpora and leave this one as it is."""

    def __init__(self, texts: dict[str, ToolText], selected: dict[str, list[Description]] | None = None):
        self._texts = dict(sorted(texts.items()))
        self._cache: dict[str, list[Description]] = dict(selected or {})
        self._fixed = set(selected or {})
        """Tools whose descriptions are a fixed selection (a subsample), not all combinations."""

    @classmethod
    def load(cls, builtin_dir: Path | None = None, user_dir: Path | None = None) -> Corpus:
        texts = _read_dir(builtin_dir or builtin_corpus_dir())
        for tool, text in _read_dir(user_dir or user_corpus_dir()).items():
            texts[tool] = texts[tool].merged(text) if tool in texts else text
        return cls(texts)

    def tools(self) -> list[str]:
        return list(self._texts)

    def text(self, tool: str) -> ToolText:
        if tool not in self._texts:
            raise LanguageError(
                f"tool {tool!r} has no descriptions: add some with 'atla-ms tools import ... --describe \"TEXT\"' "
                f"or 'atla-ms language describe --tool {tool}'"
            )
        return self._texts[tool]

    def descriptions(self, tool: str) -> list[Description]:
        if tool not in self._cache:
            descriptions = self.text(tool).descriptions()
            if not descriptions:
                self._texts.pop(tool, None)
                return self.descriptions(tool)  # raises the error above
            self._cache[tool] = descriptions
        return self._cache[tool]

    def subsample(self, per_tool: int, seed: int = 0, tools: list[str] | None = None) -> Corpus:
        """At most ``per_tool`` descriptions of each tool (seeded, ids kept): a smaller table to
        embed when a run does not need all 800 per tool."""
        rng = np.random.default_rng(seed)
        selected = {}
        for tool in tools or self.tools():
            options = self.descriptions(tool)
            keep = sorted(rng.choice(len(options), size=min(per_tool, len(options)), replace=False).tolist())
            selected[tool] = [options[i] for i in keep]
        return Corpus({t: self._texts[t] for t in selected}, selected)

    def all_descriptions(self) -> list[Description]:
        return [d for tool in self.tools() for d in self.descriptions(tool)]

    def sample(self, tool: str, rng: np.random.Generator) -> Description:
        """One description of ``tool`` drawn with the caller's seeded generator."""
        options = self.descriptions(tool)
        return options[int(rng.integers(len(options)))]

    def digest(self) -> str:
        """Hash of every description id and text: the embedding cache's key."""
        h = hashlib.sha256()
        for d in self.all_descriptions():
            h.update(d.id.encode())
            h.update(b"\0")
            h.update(d.text.encode())
            h.update(b"\1")
        return h.hexdigest()[:16]

    # --- ablation edits -------------------------------------------------------------------

    def with_replaced(self, tool: str, sentences: list[str]) -> Corpus:
        """The paper's single-sentence ablation: ``tool`` described only by ``sentences``."""
        sentences = [s.strip() for s in sentences if s.strip()]
        if not sentences:
            raise LanguageError("give at least one non-empty sentence to replace the descriptions with")
        name = self._texts[tool].name if tool in self._texts else tool
        return Corpus({**self._texts, tool: ToolText(tool, name, {}, tuple(sentences))}, self._selected_except(tool))

    def without_phrase(self, tool: str, phrase: str) -> Corpus:
        """The paper's "handle" ablation: remove a word or phrase from all of a tool's texts."""
        if not phrase.strip():
            raise LanguageError("the phrase to remove is empty")
        pattern = re.compile(rf"\b{re.escape(phrase.strip())}\b", re.IGNORECASE)
        text = self.text(tool)

        def strip(s: str) -> str:
            s = pattern.sub("", s)
            s = re.sub(r"\s+([,.;:])", r"\1", re.sub(r"\s{2,}", " ", s))
            return s.strip()

        edited = replace(
            text,
            paragraphs={f: tuple(strip(p) for p in ps) for f, ps in text.paragraphs.items()},
            free=tuple(strip(t) for t in text.free),
        )
        selected = self._selected_except(tool)
        if tool in self._fixed:
            selected[tool] = [Description(d.id, d.tool, strip(d.text)) for d in self._cache[tool]]
        return Corpus({**self._texts, tool: edited}, selected)

    def _selected_except(self, tool: str) -> dict[str, list[Description]]:
        return {t: self._cache[t] for t in self._fixed if t != tool}


def _read_dir(directory: Path) -> dict[str, ToolText]:
    texts = {}
    if directory.is_dir():
        for path in sorted(directory.glob("*.json")):
            try:
                data = json.loads(path.read_text())
            except json.JSONDecodeError as exc:
                raise LanguageError(f"{path} is not valid JSON ({exc}); fix or delete it") from exc
            text = ToolText.from_json(data, path)
            texts[text.tool] = text
    return texts


def write_tool_text(text: ToolText, directory: Path) -> Path:
    """Write one tool's corpus file atomically (temporary file, then rename)."""
    return write_text_atomic(
        directory / f"{text.tool}.json", json.dumps(text.to_json(), indent=2, ensure_ascii=False) + "\n"
    )


def add_paragraphs(tool: str, feature: str, paragraphs: list[str], directory: Path, name: str | None = None) -> Path:
    """Append paragraphs of one feature to ``tool``'s file in ``directory`` (created if needed)."""
    if feature not in FEATURES:
        raise LanguageError(f"unknown feature {feature!r}: use one of {', '.join(FEATURES)}")
    existing = _read_dir(directory).get(tool) if directory.is_dir() else None
    base = existing or ToolText(tool, name or tool)
    return write_tool_text(base.merged(ToolText(tool, base.name, {feature: tuple(paragraphs)})), directory)


def add_free_descriptions(tool: str, texts: list[str], directory: Path, name: str | None = None) -> Path:
    """Append free-form descriptions (an imported tool's ``--describe``) to ``tool``'s file."""
    texts = [t.strip() for t in texts if t and t.strip()]
    if not texts:
        raise LanguageError("a description is empty: give a sentence or two about the tool's shape and use")
    existing = _read_dir(directory).get(tool) if directory.is_dir() else None
    base = existing or ToolText(tool, name or tool)
    return write_tool_text(base.merged(ToolText(tool, base.name, {}, tuple(texts))), directory)


def build_builtin_corpus(directory: Path | None = None) -> list[Path]:
    """Write ``assets/descriptions`` from the authored facts (developers)."""
    directory = directory or builtin_corpus_dir()
    return [
        write_tool_text(
            ToolText(tool, facts()[tool][0], {f: tuple(p) for f, p in compose_paragraphs(tool).items()}), directory
        )
        for tool in sorted(facts())
    ]
