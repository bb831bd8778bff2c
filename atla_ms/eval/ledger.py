"""``experiment.json``, an experiment's ledger: for each finished run, what it was trained and
adapted with, its wall times, parameter counts and training curve, beside the ``results.csv``
that holds its adaptation curves. Together the two files are a run's results without its run
folder, so an experiment too long for one sitting continues from what a published page
keeps (docs/results/NAME/ holds both): a run whose entry matches the trial it would train,
and whose curves are all in the CSV, is carried instead of trained again.

A match is strict: the same training config (the method's width written out), the same
protocol as records compare it, and the same descriptions. Anything else trains the run.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from atla_ms.atomic import write_text_atomic
from atla_ms.errors import EvaluationError, UserFacingError
from atla_ms.eval.curves import Curve
from atla_ms.eval.protocol import AdaptationProtocol
from atla_ms.eval.records import curve_ablations, timing
from atla_ms.eval.results_file import read_results_csv
from atla_ms.eval.trial import Trial
from atla_ms.language.corpus import Corpus
from atla_ms.learners.config import TrainConfig
from atla_ms.learners.logger import read_metrics

LEDGER = "experiment.json"
RESULTS = "results.csv"


def _training_curve(run_dir: Path) -> dict[str, list]:
    """The running-average training return against transitions, from ``metrics.csv``, and
    the deterministic checkpoint score where the run was scored (None between scorings)."""
    rows = read_metrics(run_dir)
    if rows is None:
        raise EvaluationError(f"{run_dir} has no metrics.csv: only a trained run has a training curve")
    curve = {
        "transitions": [int(r["transitions"]) for r in rows],
        "running_return": [float(r["train/running_return"]) for r in rows],
    }
    if any(r.get("train/checkpoint_score") for r in rows):
        curve["checkpoint_score"] = [float(v) if (v := r.get("train/checkpoint_score")) else None for r in rows]
    return curve


def _parsed(entry: dict | None) -> tuple[TrainConfig, AdaptationProtocol] | None:
    """An entry's training config and protocol; None for no entry or one that does not parse
    (written by another version: its run is trained again rather than carried)."""
    if entry is None:
        return None
    try:
        return TrainConfig.from_dict(entry["config"]), AdaptationProtocol.from_record(entry["protocol"])
    except (KeyError, UserFacingError):
        return None


def _curves_of(trial: Trial, curves: list[Curve]) -> list[Curve]:
    """The curves of ``trial``'s run in a list of an experiment's curves."""
    ablations = curve_ablations(trial.config, trial.protocol)
    return [
        c
        for c in curves
        if (c.method, c.train_seed, tuple(c.ablations)) == (trial.config.method, trial.config.seed, ablations)
    ]


@dataclass
class Ledger:
    """The entries of one experiment folder, by run name, and the curves its CSV holds."""

    folder: Path
    entries: dict[str, dict] = field(default_factory=dict)
    curves: list[Curve] = field(default_factory=list)
    corpus: str = field(default_factory=lambda: Corpus.load().digest())

    @classmethod
    def read(cls, folder: Path) -> Ledger:
        """The folder's ledger; an empty one where it has none (an experiment started before
        ledgers, or a new one). A damaged ledger is an error: carrying from it could keep
        results of another protocol."""
        ledger, path = cls(Path(folder)), Path(folder) / LEDGER
        if not path.is_file():
            return ledger
        try:
            ledger.entries = json.loads(path.read_text())["runs"]
        except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError) as exc:
            raise EvaluationError(
                f"{path} is damaged ({exc}): restore it, or delete it to train its runs again"
            ) from None
        if ledger.entries and (ledger.folder / RESULTS).is_file():
            ledger.curves = read_results_csv(ledger.folder / RESULTS)
        return ledger

    def carried(self, trial: Trial) -> list[Curve] | None:
        """``trial``'s curves as the ledger keeps them, if its entry matches the trial exactly
        and the CSV holds every curve the entry counted; None otherwise."""
        entry = self.entries.get(trial.name)
        if (parsed := _parsed(entry)) is None:
            return None
        config, protocol = parsed
        same = (
            config == trial.config.resolved()
            and protocol.comparable(config.episodes_per_collect)
            == trial.protocol.comparable(config.episodes_per_collect)
            and entry.get("corpus") == self.corpus
        )
        curves = _curves_of(trial, self.curves)
        return curves if same and len(curves) == entry.get("curves") else None

    def record(self, trial: Trial, curves: list[Curve]) -> None:
        """The entry of a run trained and evaluated in its folder (``curves``: its own)."""
        params = trial.run_dir / "parameters.json"
        self.entries[trial.name] = {
            "config": trial.config.resolved().to_dict(),
            "protocol": trial.protocol.to_record(),
            "corpus": self.corpus,
            "curves": len(curves),
            "timing": {k: v for k, v in timing(trial.run_dir).items() if k in ("train_s", "eval_s")},
            "parameters": json.loads(params.read_text()) if params.is_file() else {},
            "training": _training_curve(trial.run_dir),
        }

    def best_checkpoints(self) -> dict[tuple[str, int], int]:
        """(method, seed) -> the training transitions at which each plain run's ``best.pt`` was
        written. The trainer keeps the checkpoint of the highest running training return, or
        of the highest deterministic score where the run was scored (the first, on a tie), so a
        longer budget's point can be an early checkpoint: a budget study says which one it adapted."""
        out = {}
        for entry in self.entries.values():
            if (parsed := _parsed(entry)) is None or not isinstance(entry.get("training"), dict):
                continue
            (config, protocol), training = parsed, entry["training"]
            score = training.get("checkpoint_score" if config.score_episodes else "running_return")
            transitions = training.get("transitions")
            if score and transitions and not curve_ablations(config, protocol):
                best = max((i for i, s in enumerate(score) if s is not None), key=score.__getitem__)  # the first
                out[config.method, config.seed] = transitions[best]
        return out

    def write(self, names: list[str]) -> Path:
        """Keeps the entries of ``names`` alone (the runs whose rows the folder's CSV now
        holds, in its order) and writes them."""
        self.entries = {n: self.entries[n] for n in names}
        return write_text_atomic(self.folder / LEDGER, json.dumps({"runs": self.entries}, indent=1))
