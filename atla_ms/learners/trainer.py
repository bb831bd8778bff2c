"""The in-process driver: meta-training (Alg. 1) and multi-task training on one environment,
without Ray (test-time adaptation, Alg. 2, is in :mod:`.adaptation`). Tests use it, and it is
the reference the Ray runtime must reproduce.

A run directory holds everything: ``config.json``, ``metrics.csv``, TensorBoard events under
``tb/``, ``checkpoints/last.pt`` (+ buffers) and ``checkpoints/best.pt`` (the highest
running-average training return), so that ``resume`` continues exactly where a run stopped.
"""

from __future__ import annotations

import csv
import json
import time
from collections import deque
from dataclasses import asdict, dataclass, field, fields, is_dataclass
from pathlib import Path

import numpy as np
import torch

from atla_ms.learners.checkpoint import CheckpointError, load_checkpoint, restore_rng, rng_state, save_checkpoint
from atla_ms.learners.learner import Learner
from atla_ms.learners.methods import ConfigError, MethodSpec, get_method
from atla_ms.learners.networks import ObsSpec
from atla_ms.learners.reptile import ReptileConfig
from atla_ms.learners.rollout import collect, make_collection_env, make_task_env, obs_spec_of
from atla_ms.learners.sac import SAC, SACConfig

METRICS = (
    "iteration",
    "tool",
    "episodes",
    "transitions",
    "updates",
    "train/episode_return",
    "train/running_return",
    "train/success",
    "losses/critic",
    "losses/actor",
    "losses/entropy",
    "meta/step_norm",
    "meta/meta_sample_fraction",
    "time/collect_s",
    "time/update_s",
)


@dataclass
class TrainConfig:
    """Everything a training run needs; saved as ``config.json`` in its run directory."""

    task: str = "push"
    """Tool task: push, lift, sweep or hammer."""
    method: str = "atla"
    """atla, at-tinyla, at, at-xl, sac-la or sac."""
    obs: str = "state"
    """Observation mode: state or rgb."""
    iterations: int = 10
    """Meta iterations (one tool each); multi-task methods run iterations x B collection rounds."""
    episodes_per_collect: int = 1
    """Episodes collected per base iteration (the paper's budget implies 20)."""
    seed: int = 0
    tools: list[str] | None = None
    """Training tools (default: the train split)."""
    descriptions_per_tool: int = 100
    """Descriptions per tool embedded for the run (up to 800; fewer embed faster)."""
    language: str = "text"
    """text (the descriptions), or random: a fixed random vector per description (control)."""
    corpus_edits: list[str] = field(default_factory=list)
    """Ablation edits of the corpus: 'replace:TOOL:SENTENCE' or 'remove:TOOL:PHRASE'."""
    sac: SACConfig = field(default_factory=SACConfig)
    reptile: ReptileConfig = field(default_factory=ReptileConfig)
    multitask_capacity: int = 100000
    """Replay capacity of the multi-task baselines (transitions)."""
    running_average: int = 20
    """Episodes in the running average that picks the best checkpoint."""
    checkpoint_every: int = 1
    """Write checkpoints/last.pt every this many iterations."""
    save_buffers: bool = True
    """Save replay buffers with last.pt so that a resumed run continues exactly."""
    torch_threads: int = 1
    """torch intra-op threads of the learner."""
    overlap_collection: bool = False
    """Multi-task baselines: collect the next round while the learner updates on this one, with
    the weights from before that update (one round stale; the last round of an iteration is
    not overlapped, so checkpoints stay exact). Off: the paper's strictly sequential SAC."""

    @classmethod
    def from_dict(cls, d: dict) -> TrainConfig:
        kwargs = dict(d)
        kwargs["sac"] = SACConfig(**kwargs.get("sac", {}))
        kwargs["reptile"] = ReptileConfig(**kwargs.get("reptile", {}))
        return cls(**{f.name: kwargs[f.name] for f in fields(cls) if f.name in kwargs})


def _to_jsonable(obj):
    return asdict(obj) if is_dataclass(obj) else obj


def apply_corpus_edits(corpus, edits: list[str]):
    """The paper's description ablations, spelled 'replace:TOOL:SENTENCE' / 'remove:TOOL:PHRASE'."""
    for edit in edits:
        kind, _, rest = edit.partition(":")
        tool, _, text = rest.partition(":")
        if kind == "replace" and tool and text:
            corpus = corpus.with_replaced(tool, [text])
        elif kind == "remove" and tool and text:
            corpus = corpus.without_phrase(tool, text)
        else:
            raise ConfigError(f"bad corpus edit {edit!r}: use 'replace:TOOL:SENTENCE' or 'remove:TOOL:PHRASE'")
    return corpus


def build_language(config: TrainConfig, method: MethodSpec, tools: list[str], progress: bool = True):
    """The embedding table of the run's tools (plus the test split, for adaptation)."""
    if not method.uses_language:
        return None
    from atla_ms.language.corpus import Corpus
    from atla_ms.language.embeddings import embed_corpus
    from atla_ms.language.encoder import TextEncoder
    from atla_ms.tools import tool_names

    corpus = apply_corpus_edits(Corpus.load(), config.corpus_edits)
    wanted = list(dict.fromkeys([*tools, *tool_names("test")]))
    missing = [t for t in wanted if t not in corpus.tools()]
    if missing:
        corpus.descriptions(missing[0])  # raises the "how to add descriptions" error
    table = embed_corpus(
        corpus.subsample(config.descriptions_per_tool, seed=0, tools=wanted),
        TextEncoder(method.encoder),
        progress=progress,
    )
    if config.language == "random":
        # Control: same shapes and table, but the vectors carry no meaning.
        table.vectors = np.random.default_rng(1234).standard_normal(table.vectors.shape).astype(np.float32)
    elif config.language != "text":
        raise ConfigError(f"unknown language mode {config.language!r}: use 'text' or 'random'")
    return table


class RunLogger:
    """metrics.csv (fixed columns) and TensorBoard scalars in the run directory."""

    def __init__(self, run_dir: Path, keep_until: int | None = None):
        from torch.utils.tensorboard import SummaryWriter

        self.csv_path = run_dir / "metrics.csv"
        if keep_until is not None and self.csv_path.exists():
            # A resumed run repeats the iterations after its last checkpoint: drop their rows.
            with open(self.csv_path, newline="") as f:
                rows = [r for r in csv.DictReader(f) if int(r["iteration"]) <= keep_until]
            with open(self.csv_path, "w", newline="") as f:
                writer = csv.DictWriter(f, fieldnames=METRICS)
                writer.writeheader()
                writer.writerows(rows)
        new = not self.csv_path.exists()
        self._file = open(self.csv_path, "a", newline="")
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


class LocalCollector:
    """Collects in this process with the learner's live policy (the in-process driver's case)."""

    def __init__(self, env, spec: ObsSpec, sac: SAC, table):
        self.env, self.spec, self.sac, self.table = env, spec, sac, table

    def collect(self, tool: str, episodes: int, seed: int) -> list:
        return collect_with(self.env, self.spec, self.sac.policy, self.sac.embeddings, self.table, tool, episodes, seed)

    def submit(self, tool: str, episodes: int, seed: int) -> Collected:
        """Collects now, with the weights of now: what a remote collector submitted now returns."""
        return Collected(self.collect(tool, episodes, seed))

    def close(self) -> None:
        pass


@dataclass
class Collected:
    """A collection already made (the in-process counterpart of a pending Ray collection)."""

    episodes: list

    def result(self) -> list:
        return self.episodes


def collect_with(env, spec: ObsSpec, policy, embeddings, table, tool: str, episodes: int, seed: int) -> list:
    """One collection request: everything random in it (resets, descriptions, action noise)
    comes from ``seed``, so any worker that serves it returns the same episodes."""
    from atla_ms.learners.sac import policy_action

    generator = torch.Generator().manual_seed(seed)
    rows = None if table is None else table.rows(tool)
    return collect(
        env,
        spec,
        lambda o, r: policy_action(policy, embeddings, o, r, generator=generator),
        tool,
        episodes,
        rows,
        np.random.default_rng(seed),
    )


class Trainer:
    """Sequences Alg. 1 (or the multi-task baselines) over a learner and a collector, and
    keeps the run directory. The learner and collector are local objects here; the Ray
    runtime passes remote ones with the same methods."""

    def __init__(
        self,
        config: TrainConfig,
        run_dir: str | Path,
        resume: bool = False,
        progress: bool = True,
        runtime=None,
        read_only: bool = False,
    ):
        self.config = config
        self.method = get_method(config.method)
        if config.overlap_collection and self.method.meta:
            raise ConfigError(
                f"overlap_collection applies to the multi-task baselines (sac, sac-la), not {config.method}: Alg. 1 collects with the weights of the base update just made"
            )
        self.run_dir = Path(run_dir)
        self.progress = progress
        torch.set_num_threads(config.torch_threads)
        from atla_ms.tools import tool_names

        self.tools = list(config.tools or tool_names("train"))
        # On Ray the driver's env only gives shapes; in-process it collects (and changes tools).
        self.env = (make_collection_env if runtime is None else make_task_env)(config.task, config.obs, self.tools)
        self.spec: ObsSpec = obs_spec_of(self.env, config.obs)
        self.action_dim = int(self.env.action_space.shape[-1])
        self.table = build_language(config, self.method, self.tools, progress)
        learner_args = self.learner_args(config.seed)
        if runtime is None:
            self.learner = Learner(*learner_args)
            self.collector = LocalCollector(self.env, self.spec, self.learner.sac, self.table)
        else:
            self.learner, self.collector = runtime.start(self, learner_args)
        self.rng = np.random.default_rng(config.seed)
        self.iteration = self.episodes = self.transitions = 0
        self.recent = deque(maxlen=config.running_average)
        self.best = -float("inf")
        if resume or read_only:
            self._resume()
        else:
            if (self.run_dir / "checkpoints" / "last.pt").exists():
                raise CheckpointError(
                    f"{self.run_dir} already holds a run; resume it with --resume or choose another run directory"
                )
            self.run_dir.mkdir(parents=True, exist_ok=True)
            (self.run_dir / "config.json").write_text(json.dumps(asdict(config), indent=2, default=_to_jsonable) + "\n")
        # read_only: opened for evaluation; nothing in the run directory is written.
        self.logger = None if read_only else RunLogger(self.run_dir, keep_until=self.iteration if resume else None)

    def learner_args(self, seed: int) -> tuple:
        """Positional arguments of this run's :class:`Learner` (also those of its adaptations)."""
        c = self.config
        return (
            self.spec,
            self.action_dim,
            None if self.table is None else self.table.vectors,
            self.method,
            c.sac,
            c.reptile,
            c.multitask_capacity,
            seed,
            c.torch_threads,
        )

    # --- identity and checkpoints ----------------------------------------------------------

    @property
    def identity(self) -> dict:
        return {
            "method": self.method.name,
            "task": self.config.task,
            "obs": self.spec.to_dict(),
            "embed_dim": None if self.table is None else self.table.dim,
            "encoder": None if self.table is None else self.table.encoder_key,
        }

    def state(self) -> dict:
        return {
            "identity": self.identity,
            "config": json.loads(json.dumps(asdict(self.config), default=_to_jsonable)),
            "learner": self.learner.state(),
            "rng": rng_state(self.rng),
            "counters": {
                "iteration": self.iteration,
                "episodes": self.episodes,
                "transitions": self.transitions,
                "best": self.best,
                "recent": list(self.recent),
            },
        }

    def save(self, name: str = "last.pt") -> Path:
        directory = self.run_dir / "checkpoints"
        path = save_checkpoint(directory / name, self.state())
        if name == "last.pt" and self.config.save_buffers:
            self.learner.save_buffer(directory / "buffer.npz")
        return path

    def _resume(self) -> None:
        state = load_checkpoint(self.run_dir / "checkpoints" / "last.pt", expect=self.identity)
        self.learner.load_state(state["learner"])
        restore_rng(self.rng, state["rng"])
        c = state["counters"]
        self.iteration, self.episodes, self.transitions, self.best = (
            c["iteration"],
            c["episodes"],
            c["transitions"],
            c["best"],
        )
        self.recent.extend(c["recent"])
        buffer_path = self.run_dir / "checkpoints" / "buffer.npz"
        if buffer_path.exists():
            self.learner.load_buffer(buffer_path)

    # --- collection ------------------------------------------------------------------------

    def collect(self, tool: str, episodes: int) -> list:
        return self.receive(self.submit(tool, episodes))

    def submit(self, tool: str, episodes: int):
        """Start a collection with the current weights (each request draws its seed here)."""
        return self.collector.submit(tool, episodes, int(self.rng.integers(2**31 - 1)))

    def receive(self, pending) -> list:
        """Wait for a submitted collection and count what it delivered."""
        out = pending.result()
        for e in out:
            self.recent.append(e.episode_return)
            self.episodes += 1
            self.transitions += len(e)
        return out

    # --- training --------------------------------------------------------------------------

    def run(self, iterations: int | None = None) -> Path:
        """Train until ``iterations`` (default: the config's) and return the best checkpoint."""
        from tqdm import tqdm

        total = iterations or self.config.iterations
        bar = tqdm(
            total=total,
            initial=self.iteration,
            desc=f"{self.method.name} {self.config.task}",
            unit="iter",
            disable=not self.progress,
        )
        started, updates_at_start = time.perf_counter(), self.learner.updates
        try:
            while self.iteration < total:
                row = self._meta_iteration() if self.method.meta else self._multitask_iteration()
                self.iteration += 1
                running = float(np.mean(self.recent)) if self.recent else 0.0
                row.update(
                    {
                        "iteration": self.iteration,
                        "episodes": self.episodes,
                        "transitions": self.transitions,
                        "updates": self.learner.updates,
                        "train/running_return": running,
                    }
                )
                self.logger.log(row)
                if running > self.best:
                    self.best = running
                    self.save("best.pt")
                if self.iteration % self.config.checkpoint_every == 0 or self.iteration == total:
                    self.save("last.pt")
                bar.update(1)
                rate = (row["updates"] - updates_at_start) / (time.perf_counter() - started)
                bar.set_postfix(
                    tool=row["tool"],
                    ret=f"{row['train/episode_return']:.2f}",
                    avg=f"{running:.2f}",
                    episodes=self.episodes,
                    transitions=self.transitions,
                    upd_s=f"{rate:.1f}",
                )
        finally:
            bar.close()
        return self.run_dir / "checkpoints" / "best.pt"

    def _meta_iteration(self) -> dict:
        cfg, learner = self.config.reptile, self.learner
        tool = str(self.rng.choice(self.tools))
        learner.begin_tool(tool)
        returns, successes, metrics, t_collect, t_update = [], [], {}, 0.0, 0.0
        for m in range(cfg.meta_updates):
            learner.begin_adaptation()
            for _ in range(cfg.base_iterations):
                if m == 0:  # experiences are collected only at the first meta update
                    start = time.perf_counter()
                    episodes = self.collect(tool, self.config.episodes_per_collect)
                    t_collect += time.perf_counter() - start
                    learner.add_episodes(episodes)
                    returns += [e.episode_return for e in episodes]
                    successes += [e.info["success"] for e in episodes]
                start = time.perf_counter()
                metrics = learner.base_update()
                t_update += time.perf_counter() - start
            metrics.update(learner.meta_update())
        learner.end_tool()
        return {
            "tool": tool,
            "train/episode_return": float(np.mean(returns)),
            "train/success": float(np.mean(successes)),
            "time/collect_s": t_collect,
            "time/update_s": t_update,
            **metrics,
        }

    def _multitask_iteration(self) -> dict:
        """As many collection rounds as one meta iteration (matched transition budget)."""
        returns, successes, metrics, t_collect, t_update, tools = [], [], {}, 0.0, 0.0, []
        rounds, overlap = self.config.reptile.base_iterations, self.config.overlap_collection

        def submit_round():
            tools.append(str(self.rng.choice(self.tools)))
            return self.submit(tools[-1], self.config.episodes_per_collect)

        pending = submit_round()
        for r in range(rounds):
            start = time.perf_counter()
            episodes = self.receive(pending)
            t_collect += time.perf_counter() - start
            returns += [e.episode_return for e in episodes]
            successes += [e.info["success"] for e in episodes]
            if overlap and r + 1 < rounds:
                pending = submit_round()  # collects while the learner updates on this round
            start = time.perf_counter()
            metrics = self.learner.add_and_update(episodes)
            t_update += time.perf_counter() - start
            if not overlap and r + 1 < rounds:
                pending = submit_round()
        return {
            "tool": "+".join(tools),
            "train/episode_return": float(np.mean(returns)),
            "train/success": float(np.mean(successes)),
            "time/collect_s": t_collect,
            "time/update_s": t_update,
            **metrics,
        }

    def parameter_counts(self) -> dict[str, int]:
        return self.learner.parameter_counts()

    def close(self) -> None:
        if self.logger is not None:
            self.logger.close()
        self.collector.close()
        self.env.close()
