"""Language benchmarks: descriptions embedded per second, batched vs one at a time."""

from __future__ import annotations

import time
from pathlib import Path

from atla_ms.language.corpus import Corpus
from atla_ms.language.encoder import TextEncoder
from benchmarks.common import Figure


def run(quick: bool = False) -> list[Figure]:
    corpus = Corpus.load(user_dir=Path("/nonexistent"))
    texts = [d.text for d in corpus.descriptions("hammer")]
    n = 64 if quick else 256
    figures = []
    for name in ("minilm", "minilm-tiny"):
        encoder = TextEncoder(name)
        encoder.encode(texts[:8])  # warm up
        start = time.perf_counter()
        for text in texts[: n // 4]:
            encoder.encode([text])
        single = (n // 4) / (time.perf_counter() - start)
        start = time.perf_counter()
        encoder.encode(texts[:n], batch_size=64)
        batched = n / (time.perf_counter() - start)
        figures.append(Figure(f"{name}: descriptions/s batched (64) vs one at a time", batched, single, "desc/s"))
    return figures
