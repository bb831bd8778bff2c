"""Wall time of the main job (``atla-ms quickstart``) and where it goes: collection, learner
updates, adaptation to the test tools, and the rest (Ray start, env and model loading,
embedding, checkpoints). Each share is printed against the job's total wall time."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from benchmarks.common import Figure


def run(quick: bool = False) -> list[Figure]:
    from atla_ms.eval.experiment import quickstart_config, run_experiment
    from atla_ms.learners.logger import read_metrics

    budget = "tiny" if quick else "quick"
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run_experiment(
            quickstart_config(budget),
            Path(tmp),
            progress=False,
        )
        total = time.perf_counter() - start
        run_dir = Path(tmp) / "runs" / "atla-seed0"
        rows = read_metrics(run_dir)
        collect = sum(float(r["time/collect_s"]) for r in rows)
        update = sum(float(r["time/update_s"]) for r in rows)
        evaluation = json.loads((run_dir / "timing.json").read_text())["eval_s"]
    rest = total - collect - update - evaluation
    return [
        Figure(f"main job ({budget}) wall time", total, total, "s"),
        Figure("  collection (Ray rollout workers) share", collect, total, "s", higher_is_better=False),
        Figure("  learner updates share", update, total, "s", higher_is_better=False),
        Figure("  adaptation to the 9 test tools share", evaluation, total, "s", higher_is_better=False),
        Figure("  the rest (startup, embedding, checkpoints) share", rest, total, "s", higher_is_better=False),
    ]
