"""``atla-ms language``: the description corpus, the frozen encoder, the embedding cache, the
t-SNE picture and the description generator."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import tyro

from atla_ms.arguments import CommaSeparated
from atla_ms.cli import Command
from atla_ms.errors import LanguageError

CorpusDir = Annotated[
    Path | None, tyro.conf.arg(help="user corpus directory (default: $ATLA_MS_CORPUS_DIR or the user data dir)")
]


@dataclass(frozen=True)
class EncoderOptions:
    corpus_dir: CorpusDir = None
    encoder: str = "minilm"
    """minilm (default, offline), minilm-tiny (offline BERT-Tiny stand-in), bert-base, bert-tiny,
    or a Hugging Face id / local folder."""
    pooling: Literal["mean", "cls"] | None = None
    """Override the encoder's pooling."""
    cache_dir: Path | None = None
    """Embedding cache (default: $ATLA_MS_CACHE_DIR/embeddings or the user cache dir)."""
    batch_size: int = 64


def _embed(o: EncoderOptions):
    from atla_ms.language.corpus import Corpus
    from atla_ms.language.embeddings import cache_path, embed_corpus
    from atla_ms.language.encoder import TextEncoder

    corpus = Corpus.load(user_dir=o.corpus_dir)
    encoder = TextEncoder(o.encoder, pooling=o.pooling)
    path = cache_path(corpus, encoder.key, o.cache_dir)
    hit = path.exists()
    table = embed_corpus(corpus, encoder, cache_dir=o.cache_dir, batch_size=o.batch_size)
    print(
        f"{'cache hit' if hit else 'embedded'}: {len(table.ids)} descriptions of {len(set(table.tools))} tools, "
        f"{table.dim}-d ({encoder.key}) in {path}"
    )
    return table


def embed(o: EncoderOptions) -> int:
    _embed(o)
    return 0


def stats(o: EncoderOptions) -> int:
    from atla_ms.language.corpus import Corpus
    from atla_ms.language.embeddings import cache_path
    from atla_ms.language.encoder import resolve_spec

    corpus = Corpus.load(user_dir=o.corpus_dir)
    spec = resolve_spec(o.encoder, o.pooling)
    counts = {t: len(corpus.descriptions(t)) for t in corpus.tools()}
    path = cache_path(corpus, spec.key, o.cache_dir)
    print(f"tools: {len(counts)}")
    print(
        f"descriptions per tool: min {min(counts.values())}, max {max(counts.values())}, total {sum(counts.values())}"
    )
    print(
        f"encoder: {spec.model} ({spec.pooling} pooling"
        f"{f', {spec.layers} layers' if spec.layers else ''}"
        f"{f', projected to {spec.project_to}-d' if spec.project_to else ''})"
    )
    print(f"corpus digest: {corpus.digest()}")
    print(f"cache: {path} ({'present' if path.exists() else 'not built yet: run atla-ms language embed'})")
    return 0


@dataclass(frozen=True)
class Tsne:
    encoding: Annotated[EncoderOptions, tyro.conf.arg(name="")] = field(default_factory=EncoderOptions)
    out: Path = Path("tsne.png")
    per_tool: int = 100
    """Descriptions drawn per tool (seeded)."""


def tsne(o: Tsne) -> int:
    from atla_ms.language.tsne import plot_tsne
    from atla_ms.tools import tool_names

    table = _embed(o.encoding)
    print(f"wrote {plot_tsne(table, o.out, per_tool=o.per_tool, test_tools=set(tool_names('test')))}")
    return 0


@dataclass(frozen=True)
class Generate:
    pass


def generate(o: Generate) -> int:
    from atla_ms.language.corpus import build_builtin_corpus

    paths = build_builtin_corpus()
    print(f"wrote {len(paths)} corpus files under {paths[0].parent if paths else '-'}")
    return 0


@dataclass(frozen=True)
class Describe:
    tool: str
    name: str | None = None
    """How to name the tool in the prompt (default: the corpus's, or "a TOOL")."""
    n: int = 10
    """Answers per feature."""
    features: CommaSeparated[str] = ("shape", "geometry", "common use", "purpose")
    base_url: str | None = None
    """Default: $ATLA_MS_LLM_BASE_URL or $OPENAI_BASE_URL."""
    model: str | None = None
    """Default: $ATLA_MS_LLM_MODEL."""
    api_key: str | None = None
    """Default: $ATLA_MS_LLM_API_KEY or $OPENAI_API_KEY (never printed)."""
    timeout: float = 30.0
    retries: int = 3
    corpus_dir: CorpusDir = None


def describe(o: Describe) -> int:
    from atla_ms.language.corpus import Corpus, add_paragraphs, user_corpus_dir
    from atla_ms.language.describe import EndpointConfig, generate_paragraphs

    if not o.features:
        raise LanguageError("--features is empty: name at least one (e.g. --features shape,purpose)")
    config = EndpointConfig.from_env(o.base_url, o.model, o.api_key, timeout=o.timeout, retries=o.retries)
    corpus = Corpus.load(user_dir=o.corpus_dir)
    name = corpus.text(o.tool).name if o.tool in corpus.tools() else (o.name or f"a {o.tool}")
    answers = generate_paragraphs(config, name, list(o.features), o.n)
    target = o.corpus_dir or user_corpus_dir()
    for feature, paragraphs in answers.items():
        path = add_paragraphs(o.tool, feature, paragraphs, target, name=name)
    print(f"added {sum(len(p) for p in answers.values())} paragraph(s) for {o.tool} to {path}")
    return 0


COMMANDS = {
    "embed": Command(EncoderOptions, embed, "embed the whole corpus once and cache the table"),
    "stats": Command(EncoderOptions, stats, "tools, descriptions per tool, encoder, corpus digest, cache path"),
    "tsne": Command(Tsne, tsne, "PCA-50 + t-SNE picture of the embeddings, one colour per tool"),
    "generate": Command(Generate, generate, "rewrite assets/descriptions from the authored facts (developers)"),
    "describe": Command(Describe, describe, "ask an OpenAI-compatible endpoint for descriptions (the paper's prompt)"),
}
