"""An experiment's trials side by side on a Ray cluster, as Ray Tune trials.

Tune is used as a scheduler and nothing else: each :class:`~atla_ms.eval.trial.Trial` is one
Tune trial (a grid over trial indices, no search), which reserves its driver and its rollout
actors as one placement group packed on one node (``STRICT_PACK``: the learner and its workers
exchange weights and episodes every iteration). Tune runs as many at once as the cluster's
resources and ``concurrent`` allow, and retries a trial whose process or node died
(``max_failures``). It keeps no checkpoints of its own: a retried trial resumes from its run
directory's ``last.pt``, which is why run directories must live on a path every node reaches.

Results stream: each time a trial completes, ``results.csv`` is rewritten from the
``eval.json`` of every trial done so far (one file per run, so nothing is counted twice).
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable
from pathlib import Path

from atla_ms.errors import ConfigError, EvaluationError
from atla_ms.eval.curves import Curve
from atla_ms.eval.trial import Trial, end_attempt, note_attempt


def _trainable(config: dict, trials: list[Trial]) -> None:
    import ray
    from ray import tune

    trial = trials[config["index"]]
    attempt = note_attempt(trial.run_dir, ray.get_runtime_context().get_node_id())
    curves = trial.run(progress=False, say=lambda line: print(line, flush=True))
    end_attempt(trial.run_dir, attempt)
    tune.report({"curves": len(curves)})


def _stream_results(ours: list[Trial], on_result: Callable[[dict[str, list[Curve]]], None]):
    """A Tune callback that hands the curves of every trial done so far, by trial name, to
    ``on_result`` each time one completes (Tune is imported only when an experiment fans out)."""
    from ray import tune

    class StreamResults(tune.Callback):
        def on_trial_complete(self, iteration, trials, trial, **info):
            done = {t.name: t.recorded_curves() for t in ours}
            on_result({name: curves for name, curves in done.items() if curves})

    return StreamResults()


def check_fits(bundles: list[dict[str, float]]) -> None:
    """A trial's placement group must fit on one node, or Tune would wait for it forever. On a
    cluster that may still grow (``RAY_ADDRESS`` set: an autoscaler may add nodes) only warn."""
    import os

    import ray

    need = sum(b.get("CPU", 0.0) for b in bundles)
    biggest = max((n["Resources"].get("CPU", 0.0) for n in ray.nodes() if n["Alive"]), default=0.0)
    if need <= biggest:
        return
    message = (
        f"each run needs {need:g} CPUs on one node (1 for its driver + 1 per rollout worker) but the largest "
        f"node has {biggest:g}: lower --rollout-workers to {max(0, int(biggest) - 1)} or use bigger nodes"
    )
    if os.environ.get("RAY_ADDRESS"):
        print(f"[experiment] warning: {message} (waiting, in case the cluster scales up)", flush=True)
    else:
        raise ConfigError(message)


def run_on_tune(
    trials: list[Trial],
    storage: Path,
    concurrent: int,
    max_failures: int,
    on_result: Callable[[dict[str, list[Curve]]], None] | None = None,
    report: list[Trial] | None = None,
) -> list[Curve]:
    """Run ``trials`` as Tune trials (Ray must be initialised); returns their curves, in the
    order of ``trials``. ``storage``: Tune's own folder (trial logs, experiment state).
    ``on_result`` receives the curves of every finished trial of ``report``, by name (default:
    ``trials``), those finished before this call included, each time one completes."""
    from ray import tune

    check_fits(trials[0].bundles())
    resources = tune.PlacementGroupFactory(trials[0].bundles(), strategy="STRICT_PACK")
    trainable = tune.with_resources(tune.with_parameters(_trainable, trials=trials), resources)
    callbacks = [_stream_results(report or trials, on_result)] if on_result is not None else []
    tuner = tune.Tuner(
        trainable,
        param_space={"index": tune.grid_search(list(range(len(trials))))},
        tune_config=tune.TuneConfig(max_concurrent_trials=concurrent, reuse_actors=False),
        run_config=tune.RunConfig(
            name=f"trials-{time.strftime('%Y%m%d-%H%M%S')}",
            storage_path=str(Path(storage).resolve()),
            failure_config=tune.FailureConfig(max_failures=max_failures),
            callbacks=callbacks,
            verbose=1,
            log_to_file=True,  # each trial's output beside Tune's error files
        ),
    )
    sigint = signal.getsignal(signal.SIGINT)
    try:
        grid = tuner.fit()
    finally:  # Tune leaves its own Ctrl-C handler in place, which would swallow this process's next Ctrl-C
        signal.signal(signal.SIGINT, sigint)
    failed = [trials[r.config["index"]].name for r in grid if r.error is not None]
    if failed:
        raise EvaluationError(
            f"{len(failed)} trial(s) failed after {max_failures} retries: {', '.join(failed)} "
            f"(logs under {storage}); run the same command again to resume them from their checkpoints"
        )
    curves = [t.recorded_curves() for t in trials]
    missing = [f"{t.name}: {t.why_not_recorded() or 'recorded only now'}" for t, c in zip(trials, curves) if c is None]
    if missing:  # Tune returns normally after Ctrl-C, leaving the rest unfinished
        raise EvaluationError(
            f"interrupted before {len(missing)} run(s) finished ({'; '.join(missing)}): "
            "run the same command again to resume them from their checkpoints"
        )
    return [c for trial_curves in curves for c in trial_curves]
