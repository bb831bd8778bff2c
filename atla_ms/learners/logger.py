"""A run's logs: ``metrics.csv`` (fixed columns, one row per iteration) and TensorBoard
scalars under ``tb/``, both in the run directory. Metric names are namespaced: ``train/``,
``losses/``, ``meta/``, ``time/``."""

from __future__ import annotations

import csv
from pathlib import Path

from torch.utils.tensorboard import SummaryWriter

METRICS = (
    "iteration",
    "tool",
    "episodes",
    "transitions",
    "updates",
    "train/episode_return",
    "train/running_return",
    "train/checkpoint_score",
    "train/success",
    "losses/critic",
    "losses/actor",
    "losses/entropy",
    "meta/step_norm",
    "meta/meta_sample_fraction",
    "time/collect_s",
    "time/update_s",
)
METRICS_FILE = "metrics.csv"


def read_metrics(run_dir: Path) -> list[dict[str, str]] | None:
    """The rows of a run's ``metrics.csv`` by column name (values as written); None when the
    run has logged nothing yet. The one reader, so that no caller depends on column order."""
    path = Path(run_dir) / METRICS_FILE
    if not path.is_file():
        return None
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


class RunLogger:
    def __init__(self, run_dir: Path, keep_until: int | None = None):
        """``keep_until``: a resumed run repeats the iterations after its last checkpoint, so
        the rows after that iteration are dropped first."""
        run_dir.mkdir(parents=True, exist_ok=True)
        self.csv_path = run_dir / METRICS_FILE
        if keep_until is not None and (logged := read_metrics(run_dir)) is not None:
            rows = [r for r in logged if int(r["iteration"]) <= keep_until]
            with open(self.csv_path, "w", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=METRICS)
                writer.writeheader()
                writer.writerows(rows)
        new = not self.csv_path.exists()
        self._file = open(self.csv_path, "a", newline="")  # noqa: SIM115 (open for the run's lifetime)
        self._writer = csv.DictWriter(self._file, fieldnames=METRICS, extrasaction="ignore")
        if new:
            self._writer.writeheader()
        self.tb = SummaryWriter(str(run_dir / "tb"))

    def log(self, row: dict) -> None:
        self._writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
        self._file.flush()
        for key, value in row.items():
            if "/" in key and isinstance(value, (int, float)):
                self.tb.add_scalar(key, value, row["iteration"])
        self.tb.flush()

    def close(self) -> None:
        self._file.close()
        self.tb.close()
