"""Evaluation: the adaptation protocol, reports (tables, curves), experiments, videos."""

from atla_ms.eval.protocol import AdaptationProtocol, Curve, EvaluationError, evaluate_run, summarize

__all__ = ["AdaptationProtocol", "Curve", "EvaluationError", "evaluate_run", "summarize"]
