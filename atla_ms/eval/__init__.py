"""Evaluation: the adaptation protocol, evaluating runs, experiments, reports, plots, videos
and the user-tool command; one concept per module (docs/architecture.md)."""
