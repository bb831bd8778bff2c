"""t-SNE picture of the embedding table: PCA to 50 dimensions, then t-SNE to 2, as in the paper."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from atla_ms.language.embeddings import EmbeddingTable


def tsne_points(table: EmbeddingTable, per_tool: int = 100, seed: int = 0) -> tuple[np.ndarray, list[str]]:
    """2-D points of up to ``per_tool`` descriptions of each tool (a seeded subsample)."""
    from sklearn.decomposition import PCA
    from sklearn.manifold import TSNE

    rng = np.random.default_rng(seed)
    rows, labels = [], []
    for tool in dict.fromkeys(table.tools):
        tool_rows = table.rows(tool)
        chosen = tool_rows if len(tool_rows) <= per_tool else rng.choice(tool_rows, per_tool, replace=False)
        rows.extend(chosen.tolist())
        labels.extend([tool] * len(chosen))
    x = table.vectors[np.asarray(rows)]
    x = PCA(n_components=min(50, x.shape[1], len(x)), random_state=seed).fit_transform(x)
    perplexity = min(30.0, max(2.0, (len(x) - 1) / 3))
    points = TSNE(n_components=2, perplexity=perplexity, init="pca", random_state=seed).fit_transform(x)
    return points, labels


def plot_tsne(
    table: EmbeddingTable, out: Path, per_tool: int = 100, seed: int = 0, test_tools: set[str] | None = None
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points, labels = tsne_points(table, per_tool, seed)
    tools = list(dict.fromkeys(labels))
    cmap = plt.get_cmap("gist_ncar")
    fig, ax = plt.subplots(figsize=(11, 9), dpi=110)
    labels_arr = np.asarray(labels)
    for i, tool in enumerate(tools):
        pts = points[labels_arr == tool]
        color = cmap(i / max(1, len(tools)))
        ax.scatter(
            pts[:, 0], pts[:, 1], s=6, color=color, alpha=0.6, marker="^" if test_tools and tool in test_tools else "o"
        )
        cx, cy = np.median(pts, axis=0)
        weight = "bold" if test_tools and tool in test_tools else "normal"
        ax.annotate(
            tool,
            (cx, cy),
            fontsize=8,
            weight=weight,
            ha="center",
            bbox=dict(boxstyle="round,pad=0.15", fc="white", alpha=0.7, lw=0),
        )
    ax.set_title(f"t-SNE of description embeddings ({table.encoder_key}); bold = test tools")
    ax.set_xticks([])
    ax.set_yticks([])
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)
    return out
