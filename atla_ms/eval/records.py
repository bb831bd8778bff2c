"""Evaluation records: what an evaluation leaves in its record folder (a run itself, or
``OUT/runs/<run>`` of ``atla-ms evaluate``): ``eval.json`` (the protocol, what the curves were
adapted from, the curves), TensorBoard curves under ``tb/eval`` and ``timing.json``; and the
evaluation of runs that records each run once and reads it back after (:func:`evaluate_runs`).

One rule reads a record back, for every caller: it holds curves of the same protocol,
adapted from the run's present checkpoint (``best.pt`` unless the protocol picks ``last.pt``)
and descriptions (:func:`read_record`). A retrained checkpoint, a description added or an edit
changed makes it stale.
"""

from __future__ import annotations

import json
import shutil
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
from torch.utils.tensorboard import SummaryWriter

from atla_ms.atomic import write_text_atomic
from atla_ms.errors import EvaluationError, UserFacingError
from atla_ms.eval.curves import Curve
from atla_ms.eval.evaluation import evaluate_run
from atla_ms.eval.protocol import AdaptationProtocol
from atla_ms.language.corpus import Corpus
from atla_ms.learners.ablations import trained_ablations
from atla_ms.learners.config import TrainConfig
from atla_ms.learners.run import Run, checkpoint_path

RECORD = "eval.json"


def adapted_from(run_dir: str | Path, protocol: AdaptationProtocol) -> dict | None:
    """What a run's curves are adapted from besides the protocol (None while the run lacks the
    protocol's checkpoint): the checkpoint's path (under ``best_pt`` or ``last_pt``), size and
    modification time, the descriptions' digest and the description ablation's edits."""
    checkpoint = checkpoint_path(Path(run_dir).resolve(), protocol.checkpoint)
    if not checkpoint.is_file():
        return None
    stat = checkpoint.stat()
    return {
        f"{protocol.checkpoint}_pt": str(checkpoint),
        "size": stat.st_size,
        "mtime_ns": stat.st_mtime_ns,
        "corpus": Corpus.load().digest(),
        "edits": [asdict(e) for e in protocol.edits],
    }


def save_record(
    record_dir: Path, curves: list[Curve], protocol: AdaptationProtocol, source: dict | None, seconds: float
) -> Path:
    """``eval.json``, the TensorBoard curves and the evaluation's time in ``timing.json``;
    ``source``: :func:`adapted_from`, taken before adapting."""
    record_dir.mkdir(parents=True, exist_ok=True)
    data = {"protocol": protocol.to_record(), "units": "paper", "adapted_from": source}
    data["curves"] = [asdict(c) for c in curves]
    log_curves(record_dir, curves)
    add_time(record_dir, "eval_s", seconds, replace=True)
    return write_text_atomic(record_dir / RECORD, json.dumps(data, indent=1))


def read_record(
    record_dir: Path, run_dir: Path, protocol: AdaptationProtocol, source: dict | None = None
) -> list[Curve] | None:
    """The curves in ``record_dir`` if they were adapted with ``protocol`` from the run's
    present checkpoint and descriptions (``source``: :func:`adapted_from`, taken now when not
    given); None otherwise (absent, stale, another protocol, the first cut's units, or a run
    that cannot be read: adapting it again says what is wrong)."""
    return _read_record(record_dir, run_dir, protocol, source)[0]


def why_not_read(record_dir: Path, run_dir: Path, protocol: AdaptationProtocol) -> str:
    """Why :func:`read_record` finds no curves in ``record_dir``, in a few words ("" if it does)."""
    return _read_record(record_dir, run_dir, protocol, None)[1]


def _read_record(
    record_dir: Path, run_dir: Path, protocol: AdaptationProtocol, source: dict | None
) -> tuple[list[Curve] | None, str]:
    path = Path(record_dir) / RECORD
    source = source or adapted_from(run_dir, protocol)
    if source is None:
        return None, f"the run has no {protocol.checkpoint}.pt"
    if not path.is_file():
        return None, f"no {RECORD}"
    try:
        data = json.loads(path.read_text())
        recorded = AdaptationProtocol.from_record(data["protocol"])
        config = Run.read_config(Path(run_dir))
    except (json.JSONDecodeError, KeyError, TypeError, UserFacingError) as e:
        return None, f"{RECORD} or the run's config cannot be read ({type(e).__name__}: {e})"
    if data.get("units") != "paper":
        return None, f"{RECORD} is in the first cut's units"
    if data.get("adapted_from") != source:
        was = data.get("adapted_from")
        was = was if isinstance(was, dict) else {}  # a damaged record: no key matches
        changed = [k for k in {**source, **was} if was.get(k) != source.get(k)]
        return None, f"{RECORD} was adapted from another checkpoint or descriptions ({', '.join(changed)} differ)"
    if recorded.comparable(config.episodes_per_collect) != protocol.comparable(config.episodes_per_collect):
        return None, f"{RECORD} holds another protocol"
    try:
        curves = [Curve.from_dict(c) for c in data["curves"]]
    except (KeyError, TypeError, ValueError):  # a damaged record: adapt again
        return None, f"{RECORD}'s curves are damaged"
    ablations = curve_ablations(config, protocol)
    for c in curves:  # as curve_of names them now: an older record may lack the run's ablations
        c.ablations = ablations
    return curves, ""


def curve_ablations(config: TrainConfig, protocol: AdaptationProtocol) -> tuple[str, ...]:
    """The ablations a run's curves carry: those it was trained with, then the protocol's."""
    return tuple(dict.fromkeys([*trained_ablations(config), *protocol.ablations]))


def evaluate_and_record(
    run_dir: Path,
    protocol: AdaptationProtocol,
    rollout_workers: int,
    progress: bool,
    record_dir: Path,
    source: dict | None,
) -> list[Curve]:
    """Evaluate one run and keep the result in ``record_dir`` (the run itself, whose record an
    experiment reads back, or another folder, which leaves the run's own record as it was).
    ``source``: :func:`~atla_ms.eval.records.adapted_from`, taken before adapting (a run still
    training may replace its checkpoint meanwhile)."""
    start = time.perf_counter()
    curves = evaluate_run(run_dir, protocol, progress, rollout_workers=rollout_workers)
    save_record(record_dir, curves, protocol, source, time.perf_counter() - start)
    return curves


def record_dirs(run_dirs: list[Path], parent: Path) -> list[Path]:
    """One folder under ``parent`` per run, named after it; runs of the same name (the same
    method and seed of two experiments) are told apart by their position."""
    names = [Path(d).name for d in run_dirs]
    return [parent / (n if names.count(n) == 1 else f"{i}-{n}") for i, n in enumerate(names)]


def evaluate_runs(
    run_dirs: list[Path],
    protocol: AdaptationProtocol,
    out: Path,
    rollout_workers: int,
    progress: bool = True,
    again: bool = False,
) -> list[Curve]:
    """``atla-ms evaluate``'s work: each run's curves, kept under ``out/runs/<run>`` rather than
    in the run, so that evaluating with another protocol (an Alg. 2 variant, say) leaves the
    experiment's own record intact. A run already adapted into ``out`` with this protocol
    from its present checkpoint is read back, unless ``again``."""
    if out.exists() and not out.is_dir():
        raise EvaluationError(f"--out {out} is a file: give a folder for the report (it is made if missing)")
    records = record_dirs(run_dirs, out / "runs")
    for run_dir, record in zip(run_dirs, records):
        if Path(record).resolve() == Path(run_dir).resolve():
            raise EvaluationError(
                f"--out {out} would record over the evaluation of {run_dir} itself: choose another --out folder"
            )
    curves = []
    for number, (run_dir, record) in enumerate(zip(run_dirs, records), 1):
        source = adapted_from(run_dir, protocol)
        recorded, why = (None, "--again") if again else _read_record(record, run_dir, protocol, source)
        where = f"[evaluate] run {number}/{len(run_dirs)} {run_dir}"
        if recorded is not None:
            print(f"{where}: adapted with this protocol already, read back from {record} (--again redoes it)")
            curves.extend(recorded)
        else:
            print(f"{where}: adapting ({why})", flush=True)
            curves.extend(evaluate_and_record(run_dir, protocol, rollout_workers, progress, record, source))
    return curves


def log_curves(record_dir: Path, curves: list[Curve]) -> Path:
    """The curves as TensorBoard scalars under ``record_dir/tb/eval``, means over evaluation
    seeds: ``eval/<tool>/return`` per evaluation point (step: rounds done),
    ``explore/<tool>/return`` per round, and the mean over tools of the best and final rewards.
    A new evaluation replaces the last one's events."""
    directory = Path(record_dir) / "tb" / "eval"
    shutil.rmtree(directory, ignore_errors=True)
    writer = SummaryWriter(str(directory))
    try:
        for tool in dict.fromkeys(c.tool for c in curves):
            same = [c for c in curves if c.tool == tool]
            for i, value in enumerate(np.mean([c.returns for c in same], axis=0)):
                writer.add_scalar(f"explore/{tool}/return", float(value), i + 1)
            if same[0].eval_returns:
                for updates, value in zip(same[0].eval_updates, np.mean([c.eval_returns for c in same], axis=0)):
                    writer.add_scalar(f"eval/{tool}/return", float(value), updates)
        writer.add_scalar("eval/mean_best", float(np.mean([c.best for c in curves])), 0)
        writer.add_scalar("eval/mean_final", float(np.mean([c.final for c in curves])), 0)
    finally:
        writer.close()
    return directory


# --- timing.json -----------------------------------------------------------------------------


def timing(folder: Path) -> dict:
    """``timing.json``: train_s and eval_s, the iterations training resumed from, and (for
    Tune trials) each attempt's node and wall-clock start and end."""
    path = Path(folder) / "timing.json"
    return json.loads(path.read_text()) if path.exists() else {}


def update_timing(folder: Path, **changes) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    write_text_atomic(folder / "timing.json", json.dumps({**timing(folder), **changes}))


def add_time(folder: Path, key: str, seconds: float, replace: bool = False) -> None:
    """Training time adds up over resumes; an evaluation made again replaces the last one's."""
    update_timing(folder, **{key: seconds if replace else timing(folder).get(key, 0.0) + seconds})
