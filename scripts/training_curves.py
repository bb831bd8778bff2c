"""Training curves of several runs in one CSV and one plot, so that a comparison of how fast
runs learn (say ATLA with and without the meta buffer, docs/results.md "The push
ablations") is remade from a committed file rather than from run folders.

    python scripts/training_curves.py --csv OUT.csv --png OUT.png RUN_DIR...   # from runs
    python scripts/training_curves.py --csv IN.csv --png OUT.png               # from the CSV

One CSV row per run and iteration: the run's folder name, the iteration, the environment
transitions so far and the running-average training return (the runs' metrics.csv). The
plot has one line per run, coloured by its group (the name without its ``-seedN``).
"""

from __future__ import annotations

import argparse
import csv
import io
import re
import sys
from pathlib import Path

from atla_ms.atomic import write_text_atomic

FIELDS = ("run", "iteration", "transitions", "running_return")


def read_runs(run_dirs: list[Path]) -> list[dict]:
    rows = []
    for run_dir in run_dirs:
        metrics = run_dir / "metrics.csv"
        if not metrics.is_file():
            raise SystemExit(f"error: {run_dir} has no metrics.csv: give run folders that were trained")
        with metrics.open(newline="") as f:
            for r in csv.DictReader(f):
                rows.append(
                    {
                        "run": run_dir.name,
                        "iteration": int(r["iteration"]),
                        "transitions": int(r["transitions"]),
                        "running_return": float(r["train/running_return"]),
                    }
                )
    return rows


def write_csv(path: Path, rows: list[dict]) -> Path:
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return write_text_atomic(path, out.getvalue())


def read_csv(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return [
            {**r, "transitions": int(r["transitions"]), "running_return": float(r["running_return"])}
            for r in csv.DictReader(f)
        ]


def plot(path: Path, rows: list[dict]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(dict.fromkeys(re.sub(r"-seed\d+$", "", r["run"]) for r in rows))
    colours = {g: f"C{i}" for i, g in enumerate(groups)}
    fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
    for run in dict.fromkeys(r["run"] for r in rows):
        mine = [r for r in rows if r["run"] == run]
        group = re.sub(r"-seed\d+$", "", run)
        first = run == next(r["run"] for r in rows if re.sub(r"-seed\d+$", "", r["run"]) == group)
        ax.plot(
            [r["transitions"] for r in mine],
            [r["running_return"] for r in mine],
            color=colours[group],
            alpha=0.8,
            label=group if first else None,
        )
    ax.set_xlabel("environment transitions")
    ax.set_ylabel("running-average training return")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="*", type=Path, help="trained run folders (none: read --csv)")
    parser.add_argument("--csv", type=Path, required=True, help="written from the runs, or read without them")
    parser.add_argument("--png", type=Path, help="the plot")
    args = parser.parse_args(argv)
    if args.run_dirs:
        rows = read_runs(args.run_dirs)
        write_csv(args.csv, rows)
    elif args.csv.is_file():
        rows = read_csv(args.csv)
    else:
        print(f"error: no such CSV: {args.csv} (give run folders to write it)", file=sys.stderr)
        return 2
    if args.png:
        plot(args.png, rows)
    print(f"{len(rows)} rows of {len({r['run'] for r in rows})} runs" + (f"; plot: {args.png}" if args.png else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
