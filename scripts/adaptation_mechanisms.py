"""Which part of an Alg. 2 update makes adaptation unlearn? (docs/results.md, "Adaptation
that unlearns".)

Adapts trained runs to the test tools with variants that each switch one part of the update
off or change it, and evaluates them deterministically on the same starts (K episodes at
updates 0, 5, 10), so every difference from ``alg2`` is paired:

- ``alg2``: the paper's Alg. 2, the default;
- ``critic-frozen``: only the actor learns, on the trained critic;
- ``actor-frozen``: only the critic (and the encoder it trains) learns, its targets following;
- ``lr-1e-4``: both learn, with a third of the base learning rate;
- ``replay-training``: 30% of each batch from the run's own training replay (its meta
  buffer, or a baseline's replay), as meta-training's inner loop samples;
- ``warmup-200``: no update before the new tool's buffer holds 200 transitions.

Usage (one CSV row per run, variant, tool and evaluation point; in-process, one core), and
the table docs/results.md shows, from that CSV::

    python scripts/adaptation_mechanisms.py OUT.csv RUN_DIR... [--variants a,b] [--episodes 20]
    python scripts/adaptation_mechanisms.py --summary OUT.csv
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from atla_ms.atomic import write_text_atomic
from atla_ms.eval.protocol import method_label, paper_units
from atla_ms.eval.statistics import mean_interval
from atla_ms.learners.adaptation import EvaluationPlan, run_adaptation
from atla_ms.learners.buffers import ReplayBuffer, sample_mixed
from atla_ms.learners.learner import AdaptationOptions, Learner, Mode
from atla_ms.learners.reptile import updates_for
from atla_ms.learners.rollout import LocalCollector, make_collection_env
from atla_ms.learners.run import Run
from atla_ms.tools.library import tool_names

VARIANTS = ("alg2", "critic-frozen", "actor-frozen", "lr-1e-4", "replay-training", "warmup-200")


class VariantLearner(Learner):
    """An adapting learner whose update follows one of :data:`VARIANTS`."""

    def __init__(self, spec, sac_state, variant: str, training_replay: ReplayBuffer | None):
        warmup = 200 if variant == "warmup-200" else 0
        super().__init__(spec, Mode.ADAPTING, sac_state, AdaptationOptions(warmup_transitions=warmup))
        self.variant, self.training_replay = variant, training_replay
        if variant == "lr-1e-4":
            for optimizer in (self.sac.critic_opt, self.sac.actor_opt):
                for group in optimizer.param_groups:
                    group["lr"] = 1e-4

    def add_and_update(self, episodes):
        if self.variant in ("alg2", "lr-1e-4", "warmup-200"):
            return super().add_and_update(episodes)
        for e in episodes:
            self.buffer.add(e)
        config, sac = self.sac.config, self.sac
        fraction = 0.3 if self.variant == "replay-training" else 0.0
        for _ in range(updates_for(sum(len(e) for e in episodes), config.replay_ratio, config.batch_size)):
            batch = sample_mixed(self.buffer, self.training_replay, config.batch_size, fraction, self.rng)
            if self.variant == "critic-frozen":
                with torch.no_grad():
                    features = sac.policy.encoder(
                        {k: torch.as_tensor(v) for k, v in batch.obs.items()}, sac.language(batch.language)
                    )
                sac.actor_step(features)
            elif self.variant == "actor-frozen":
                sac.critic_step(batch)
                sac.follow_targets()  # targets follow, as in Alg. 2
            else:
                sac.update(batch)
        self.version += 1
        return {}


def summary(path: Path) -> str:
    """Per method and variant: the mean curve, the change from zero-shot to the last point and
    the paired difference from ``alg2`` at the last point (95% intervals over (tool, seed),
    seeds resampled within tools), and on how many pairs the last point is below zero-shot."""
    values: dict[tuple[str, str], dict[tuple[str, int], dict[int, float]]] = {}
    with path.open() as f:
        for row in csv.DictReader(f):
            run = values.setdefault((row["method"], row["variant"]), {})
            run.setdefault((row["tool"], int(row["seed"])), {})[int(row["updates"])] = float(row["eval_return"])
    lines = [
        "| method | variant | zero-shot | after 5 | after 10 | after 10 - zero-shot | after 10 - alg2 (paired) "
        "| after 10 < zero-shot |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for (method, variant), runs in values.items():
        last = max(next(iter(runs.values())))
        base = values.get((method, "alg2"))  # absent when the script ran without alg2: no pairs
        change = {k: v[last] - v[0] for k, v in runs.items()}
        paired = {k: v[last] - base[k][last] for k, v in runs.items()} if base and variant != "alg2" else {}
        means = [np.mean([v[u] for v in runs.values()]) for u in sorted(next(iter(runs.values())))]
        below = sum(c < 0 for c in change.values())

        def interval(scores):
            i = mean_interval(scores)
            return f"{i.estimate:+.2f} [{i.low:+.2f}, {i.high:+.2f}]"

        lines.append(
            f"| {method} | {variant} | "
            + " | ".join(f"{m:.2f}" for m in means)
            + f" | {interval(change)} | {interval(paired) if paired else ''} | {below}/{len(runs)} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    if argv is None:
        argv = sys.argv[1:]
    if argv[:1] == ["--summary"] and len(argv) == 2:
        print(summary(Path(argv[1])))
        return 0
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--variants", default=",".join(VARIANTS))
    parser.add_argument("--episodes", type=int, default=20, help="evaluation episodes per point")
    args = parser.parse_args(argv)
    variants = args.variants.split(",")
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        parser.error(f"unknown variant(s) {unknown}: choose from {', '.join(VARIANTS)}")
    torch.set_num_threads(1)
    plan, tools = EvaluationPlan(episodes=args.episodes, every=5), tool_names("test")
    rows = []
    for run_dir in args.runs:
        run = Run.open(run_dir)
        state, scale = run.trained_sac_state(), paper_units(run.config.task)
        replay = run.saved_replay() if "replay-training" in variants else None
        if replay is not None and not len(replay):
            parser.error(f"{run_dir} saved no training replay (trained without the meta buffer?): drop replay-training")
        env = make_collection_env(run.config.task, run.config.obs, [tools[0]], run.config.sim_freq)
        try:
            for variant in variants:
                for tool in tqdm(tools, desc=f"{run_dir.name} {variant}", file=sys.stderr):
                    learner = VariantLearner(run.learner_spec(0), state, variant, replay)
                    collector = LocalCollector(env, run.spec, learner.sac.policy, learner.sac.embeddings, run.table)
                    result = run_adaptation(learner, collector, tool, 10, run.config.episodes_per_collect, 0, plan=plan)
                    for updates, value in zip(result.eval_updates, result.eval_returns):
                        rows.append(
                            [method_label(run.config), run.config.seed, variant, tool, updates, round(value * scale, 4)]
                        )
        finally:
            env.close()
        text = io.StringIO()  # rewritten after every run: a stopped script keeps what it did
        csv.writer(text).writerows([["method", "seed", "variant", "tool", "updates", "eval_return"], *rows])
        write_text_atomic(args.out, text.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
