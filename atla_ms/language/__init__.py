"""Language: the tool description corpus, a frozen pretrained encoder, the cached embedding
table, the LLM description generator and the t-SNE picture."""

from atla_ms.language.corpus import Corpus, Description, LanguageError
from atla_ms.language.embeddings import EmbeddingTable, embed_corpus

__all__ = ["Corpus", "Description", "EmbeddingTable", "LanguageError", "embed_corpus"]
