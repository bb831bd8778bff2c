"""The embedding table: every corpus description encoded once and cached on disk.

The table (float32 vectors plus an index of tool and description id per row) is what the
runtime puts into the object store once for the rollout workers; transitions store a row
index, never a vector. The cache folder's name holds the encoder's key and the corpus
digest, so a changed corpus or encoder simply misses; a table is written into a hidden
staging folder and renamed into place, so an interrupted write leaves no partial cache.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from atla_ms.atomic import atomic_dir
from atla_ms.language.corpus import Corpus, LanguageError
from atla_ms.paths import user_path

VECTORS_FILE, INDEX_FILE = "embeddings.npy", "index.json"
RETIRED = ""
"""The owner of a row no tool reads any more, kept where it is because a replay stores row
indices, and a row removed would move every row after it."""


def default_cache_dir() -> Path:
    return user_path("ATLA_MS_CACHE_DIR", "cache", "") / "embeddings"


@dataclass
class EmbeddingTable:
    vectors: np.ndarray
    ids: list[str]
    tools: list[str]
    encoder_key: str
    corpus_digest: str

    def __post_init__(self):
        self._rows: dict[str, np.ndarray] = {}
        for tool in dict.fromkeys(self.tools):
            if tool != RETIRED:
                self._rows[tool] = np.array([i for i, t in enumerate(self.tools) if t == tool], dtype=np.int64)

    @property
    def dim(self) -> int:
        return int(self.vectors.shape[1])

    def rows(self, tool: str) -> np.ndarray:
        """Row indices of ``tool``'s descriptions."""
        if tool not in self._rows:
            raise LanguageError(
                f"tool {tool!r} has no descriptions in the embedding table; "
                "add descriptions, then run 'atla-ms language embed'"
            )
        return self._rows[tool]

    def keeping_first(self, tools: list[str], count: int) -> EmbeddingTable:
        """This table with each of ``tools`` left its first ``count`` rows: a policy adapting
        to one of them then reads one fixed input where it would read a new description each
        episode. The rows cut stay in place, retired, so every row keeps its index."""
        cut = {int(row) for tool in tools for row in self.rows(tool)[count:]}
        return EmbeddingTable(self.vectors, list(self.ids), self._retiring(cut), self.encoder_key, self.corpus_digest)

    def with_rows_from(self, other: EmbeddingTable, tools: list[str]) -> EmbeddingTable:
        """This table with ``tools``' rows taken from ``other`` (re-embedded from an edited or
        a larger corpus) and appended; the rows they had here stay in place, retired, so every
        other tool's rows keep their indices."""
        old = {int(row) for tool in tools if tool in self._rows for row in self._rows[tool]}
        new = [int(row) for tool in tools for row in other.rows(tool)]
        return EmbeddingTable(
            np.concatenate([self.vectors, other.vectors[new]]), [*self.ids, *(other.ids[i] for i in new)],
            [*self._retiring(old), *(other.tools[i] for i in new)], self.encoder_key, other.corpus_digest,
        )  # fmt: skip

    def _retiring(self, rows: set[int]) -> list[str]:
        """The rows' owners with ``rows`` retired."""
        return [RETIRED if i in rows else tool for i, tool in enumerate(self.tools)]

    def save(self, directory: Path) -> Path:
        """Write atomically: stage in a hidden folder beside ``directory``, then rename. Only a
        table embedded from a corpus is cached; an edited one (retired rows) is not its corpus's."""
        if RETIRED in self.tools:
            raise LanguageError("an embedding table with retired rows is not a corpus's table: it cannot be cached")
        with atomic_dir(directory, keep_existing=True) as staging:  # kept: someone else finished it first
            np.save(staging / VECTORS_FILE, self.vectors.astype(np.float32))
            index = {"encoder": self.encoder_key, "corpus": self.corpus_digest, "ids": self.ids, "tools": self.tools}
            (staging / INDEX_FILE).write_text(json.dumps(index))
        return directory

    @classmethod
    def load(cls, directory: Path) -> EmbeddingTable:
        index = json.loads((directory / INDEX_FILE).read_text())
        vectors = np.load(directory / VECTORS_FILE)
        if vectors.shape[0] != len(index["ids"]):
            raise LanguageError(
                f"embedding cache {directory} is inconsistent; delete it and run 'atla-ms language embed'"
            )
        return cls(vectors, index["ids"], index["tools"], index["encoder"], index["corpus"])


def cache_path(corpus: Corpus, encoder_key: str, cache_dir: Path | None = None) -> Path:
    return (cache_dir or default_cache_dir()) / f"{encoder_key}-{corpus.digest()}"


def embed_corpus(
    corpus: Corpus, encoder, cache_dir: Path | None = None, progress: bool = True, batch_size: int = 64
) -> EmbeddingTable:
    """The table for ``corpus`` under ``encoder``: from the cache, or computed and cached."""
    path = cache_path(corpus, encoder.key, cache_dir)
    if (path / INDEX_FILE).is_file():
        return EmbeddingTable.load(path)
    descriptions = corpus.all_descriptions()
    vectors = encoder.encode([d.text for d in descriptions], batch_size=batch_size, progress=progress)
    table = EmbeddingTable(
        vectors, [d.id for d in descriptions], [d.tool for d in descriptions], encoder.key, corpus.digest()
    )
    table.save(path)
    return table
