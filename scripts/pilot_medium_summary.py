"""The medium budget's pilot as tables (docs/results.md, "The medium budget"): the runs of
scripts/pilot_medium.sh grouped by configuration (the run folder's name less ``-seedN``),
with aggregates over (test tool, seed), P(eps2 > other) and the training tools' last running
return; the curves go to a results CSV labelled by configuration.

    python scripts/pilot_medium_summary.py runs/pilot [docs/results/pilot_medium_results.csv]
"""

from __future__ import annotations

import csv
import re
import sys
from pathlib import Path

import numpy as np

from atla_ms.eval.protocol import load_curves
from atla_ms.eval.report import aggregate_table, improvement_table, write_results_csv


def main(argv: list[str]) -> int:
    if not argv or len(argv) > 2:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    pilot = Path(argv[0])
    curves, training = [], {}
    for run_dir in sorted(pilot.glob("*-seed*")):
        config = re.sub(r"-seed\d+$", "", run_dir.name)
        # `atla-ms evaluate --out PILOT/eval` records each run under eval/runs; older pilots in the run
        recorded = pilot / "eval" / "runs" / run_dir.name / "eval.json"
        loaded = load_curves(recorded if recorded.is_file() else run_dir / "eval.json")
        if loaded is None:
            print(f"{run_dir} has no evaluation yet: run scripts/pilot_medium.sh {pilot}", file=sys.stderr)
            return 2
        for c in loaded:
            c.method = config
        curves += loaded
        with (run_dir / "metrics.csv").open() as f:
            rows = list(csv.DictReader(f))
        training.setdefault(config, []).append(float(rows[-1]["train/running_return"]))
    print(aggregate_table(curves))
    print(improvement_table(curves, reference="eps2", metrics=("best", "first", "final", "mean")))
    print("| configuration | training tools' running return at the end, per seed | mean |\n|---|---|---|")
    for config, values in training.items():
        print(f"| {config} | {', '.join(f'{v:.2f}' for v in values)} | {np.mean(values):.2f} |")
    if len(argv) == 2:
        write_results_csv(Path(argv[1]), curves)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
