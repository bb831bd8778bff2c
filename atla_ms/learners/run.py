"""A run: what one training run is, apart from training it.

A :class:`Run` holds the resolved config, the method, the training tools, the observation
spec and action size of its task, the embedding table and the run directory. Training
(:mod:`.trainer`), the Ray runtime, adaptation, evaluation and videos all take a Run;
none of them needs a trainer to know what a run is.

    run = Run.create(config, "runs/push-atla")   # a new run: writes config.json
    run = Run.open("runs/push-atla")             # an existing one: reads config.json only
    run.learner_spec(seed)                       # what builds its learners
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from atla_ms.atomic import write_text_atomic
from atla_ms.choices import CheckpointName
from atla_ms.errors import CheckpointError, ConfigError, UserFacingError
from atla_ms.language.corpus import Corpus
from atla_ms.language.embeddings import embed_corpus
from atla_ms.language.encoder import TextEncoder
from atla_ms.learners.buffers import ReplayBuffer
from atla_ms.learners.checkpoint import load_checkpoint
from atla_ms.learners.config import CorpusEdit, TrainConfig
from atla_ms.learners.learner import Learner, LearnerSpec
from atla_ms.learners.methods import MethodSpec, get_method
from atla_ms.learners.networks import ObsSpec
from atla_ms.learners.rollout import LocalCollector, make_collection_env, task_shapes
from atla_ms.learners.sac import SAC
from atla_ms.tasks import TASKS
from atla_ms.tools import get_tool, tool_names
from atla_ms.tools.library import builtin_tool_names

CONFIG_FILE = "config.json"
RANDOM_LANGUAGE_SEED = 1234


def checkpoint_path(run_dir: str | Path, name: CheckpointName) -> Path:
    """Where a run folder keeps the ``name`` checkpoint (``checkpoints/best.pt`` or
    ``last.pt``), for callers that hold the folder rather than an opened run."""
    return Path(run_dir) / "checkpoints" / f"{name}.pt"


def build_language(
    config: TrainConfig,
    method: MethodSpec,
    tools: list[str],
    progress: bool = True,
    late_edits: tuple[CorpusEdit, ...] = (),
    extra: tuple[str, ...] = (),
):
    """The embedding table of the run's tools, the test split (for adaptation) and ``extra``
    tools, or None for a method without language. ``late_edits`` edit the descriptions after
    they are sampled, so that every other tool keeps the sample it was trained with (the
    config's own edits come first, as a run trained with them saw them).

    The rows of ``tools`` and the built-in test split come first, by name; the test tools
    the user imported and ``extra`` are appended after them, by name, so that an import never
    moves a row a run's replay points to (a random-language control takes none: its vectors
    are drawn for the table's shape)."""
    if not method.uses_language:
        return None
    corpus = Corpus.load()
    for edit in config.corpus_edits:
        corpus = edit.apply(corpus)
    wanted = list(dict.fromkeys([*tools, *builtin_tool_names("test")]))
    table = _embedded(corpus, wanted, config, method, progress, late_edits)
    if config.language != "text":  # a control: same shapes and table, vectors without meaning
        noise = np.random.default_rng(RANDOM_LANGUAGE_SEED).standard_normal(table.vectors.shape)
        if config.language == "random-matched":  # and the descriptions' statistics, dimension by dimension
            noise = noise * table.vectors.std(axis=0) + table.vectors.mean(axis=0)
        table.vectors = noise.astype(np.float32)
        return table
    imported = sorted({*extra, *tool_names("test")} - set(wanted))
    if imported:
        table = table.with_rows_from(_embedded(corpus, imported, config, method, progress, late_edits), imported)
    return table


def _embedded(corpus: Corpus, tools: list[str], config: TrainConfig, method: MethodSpec, progress: bool, late_edits):
    """The table of ``tools``' descriptions: the config's sample of each, then the late edits."""
    for tool in tools:
        corpus.descriptions(tool)  # a tool without descriptions fails here, naming the fix
    subset = corpus.subsample(config.descriptions_per_tool, seed=0, tools=tools)
    for edit in late_edits:
        if edit.tool in tools:
            subset = edit.apply(subset)
    return embed_corpus(subset, TextEncoder(method.encoder), progress=progress)


@dataclass(frozen=True)
class Run:
    config: TrainConfig
    """Resolved: the head width the method decides is written out."""
    method: MethodSpec
    tools: tuple[str, ...]
    spec: ObsSpec
    action_dim: int
    table: object | None
    """The :class:`~atla_ms.language.embeddings.EmbeddingTable`, or None without language."""
    run_dir: Path

    # --- making and opening ------------------------------------------------------------------

    @classmethod
    def build(cls, config: TrainConfig, run_dir: str | Path, progress: bool = True) -> Run:
        """The run of ``config`` in ``run_dir``, touching no file there."""
        config = config.resolved()
        if config.sim_freq is None:
            config = replace(config, sim_freq=TASKS[config.task][1].sim_freq)
        method = get_method(config.method)
        tools = tuple(config.tools or tool_names("train"))
        for name in tools:
            get_tool(name)  # an unknown tool fails before the corpus is embedded
        # Written out, so that a tool imported later does not join this run when it resumes
        # (nor shift its description rows, which its replay buffer refers to).
        config = replace(config, tools=tools)
        spec, action_dim = task_shapes(config.task, config.obs)
        table = build_language(config, method, list(tools), progress)
        return cls(config, method, tools, spec, action_dim, table, Path(run_dir))

    @classmethod
    def create(cls, config: TrainConfig, run_dir: str | Path, progress: bool = True) -> Run:
        """A new run: refuses a directory that holds one, then writes ``config.json``."""
        run_dir = Path(run_dir)
        if checkpoint_path(run_dir, "last").exists():
            raise CheckpointError(
                f"{run_dir} already holds a run; resume it with --resume or choose another run directory"
            )
        run = cls.build(config, run_dir, progress)
        write_text_atomic(run_dir / CONFIG_FILE, json.dumps(run.config.to_dict(), indent=2) + "\n")
        return run

    @classmethod
    def open(cls, run_dir: str | Path, progress: bool = False) -> Run:
        """An existing run, from its ``config.json`` alone (no checkpoint or buffer is read)."""
        run_dir = Path(run_dir)
        config = cls.read_config(run_dir)
        now = TASKS[config.task][1].sim_freq
        if config.sim_freq != now:
            print(
                f"note: {run_dir} simulates {config.task} at {config.sim_freq} Hz, as it was trained; "
                f"new {config.task} runs use {now} Hz (docs/tasks.md), so do not mix the two in one comparison",
                file=sys.stderr,
            )
        return cls.build(config, run_dir, progress)

    @staticmethod
    def read_config(run_dir: Path) -> TrainConfig:
        """A run's ``config.json``, without building the run (its language table); a missing or
        damaged one is a one-line :class:`CheckpointError`."""
        path = run_dir / CONFIG_FILE
        if not run_dir.is_dir():
            raise CheckpointError(f"run directory {run_dir} does not exist")
        if not path.is_file():
            raise CheckpointError(f"{run_dir} has no {CONFIG_FILE}: is it a run directory? ('atla-ms train' makes one)")
        try:
            return TrainConfig.from_dict(json.loads(path.read_text()))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise CheckpointError(f"{path} is damaged ({exc}); restore it or train the run again") from None
        except UserFacingError as exc:
            raise CheckpointError(f"{path} is not a valid run config: {exc}") from None
        except OSError as exc:
            raise CheckpointError(f"cannot read {path} ({exc.strerror}): check its permissions") from None

    def with_tools(self, extra: list[str], progress: bool = False) -> Run:
        """This run with more tools known to its embedding table (a user's imported tool),
        their rows embedded from the corpus as it is now and appended (every row the run
        trained with keeps its index, where its replay points)."""
        if self.table is None:
            return self
        if self.config.language != "text":
            raise ConfigError(
                f"this run was trained with language={self.config.language!r}: its vectors are random draws for "
                "the tools it knew, none for a new tool's descriptions; adapt a run trained on descriptions"
            )
        table = build_language(self.config, self.method, list(self.tools), progress, extra=tuple(extra))
        if table.dim != self.table.dim:
            raise ConfigError(f"the new table is {table.dim}-d, the run's {self.table.dim}-d")
        return replace(self, table=self.table.with_rows_from(table, extra))

    def with_corpus_edits(self, edits: tuple[CorpusEdit, ...], progress: bool = False) -> Run:
        """This run adapting with edited descriptions (a description ablation applied to a
        trained run). Only tools it did not train on may change: the rows it learned with
        must stay as they were, and where they were (the edited tools' rows are appended)."""
        if self.table is None:
            raise ConfigError(
                f"{self.method.name} reads no descriptions, so a description ablation changes nothing: "
                "evaluate a method with language (atla, sac-la, at-tinyla)"
            )
        if self.config.language != "text":
            raise ConfigError(
                f"this run was trained with language={self.config.language!r}: a description ablation needs a run "
                "trained on the descriptions (language='text')"
            )
        table = build_language(self.config, self.method, list(self.tools), progress, late_edits=edits)
        # In the table built afresh rows may move (the edited tool's count changes); vectors may not.
        for tool in self.tools:
            before, after = self.table.vectors[self.table.rows(tool)], table.vectors[table.rows(tool)]
            if before.shape != after.shape or not np.allclose(before, after, rtol=0.0, atol=1e-5):
                raise ConfigError(
                    f"the edit changes the descriptions of {tool}, a tool this run trained on: "
                    "train a run with it instead ('atla-ms experiment --ablation ...')"
                )
        return replace(self, table=self.table.with_rows_from(table, sorted({e.tool for e in edits})))

    # --- what it is ------------------------------------------------------------------------

    @property
    def identity(self) -> dict:
        """What a checkpoint of this run must have been made for."""
        return {
            "method": self.method.name,
            "task": self.config.task,
            "obs": self.spec.to_dict(),
            "embed_dim": None if self.table is None else self.table.dim,
            "encoder": None if self.table is None else self.table.encoder_key,
        }

    @property
    def embeddings(self) -> np.ndarray | None:
        return None if self.table is None else self.table.vectors

    @property
    def last_checkpoint(self) -> Path:
        return checkpoint_path(self.run_dir, "last")

    @property
    def best_checkpoint(self) -> Path:
        """The checkpoint with the highest running-average training return."""
        return checkpoint_path(self.run_dir, "best")

    def checkpoint(self, name: CheckpointName) -> Path:
        """The checkpoint that ``name`` picks: ``best.pt`` or ``last.pt``."""
        return checkpoint_path(self.run_dir, name)

    @property
    def buffer_path(self) -> Path:
        """The replay buffer beside last.pt, a folder each checkpoint extends."""
        return self.run_dir / "checkpoints" / "buffer"

    @property
    def legacy_buffer_path(self) -> Path:
        """Where runs of the first cut kept theirs (one file, rewritten at every checkpoint)."""
        return self.run_dir / "checkpoints" / "buffer.npz"

    def learner_spec(self, seed: int | None = None) -> LearnerSpec:
        """What builds this run's learners: its trainer's (``seed`` None: the run's) or an
        adaptation's (the evaluation seed)."""
        c = self.config
        return LearnerSpec(
            obs=self.spec,
            action_dim=self.action_dim,
            embeddings=self.embeddings,
            meta=self.method.meta,
            sac=c.sac,
            reptile=c.reptile,
            multitask_capacity=c.multitask_capacity,
            seed=c.seed if seed is None else seed,
        )

    def collection_env(self, tools: list[str]):
        """A collection env of this run's task, observations and simulation rate, holding
        ``tools`` (what every in-process collector of the run acts in)."""
        return make_collection_env(self.config.task, self.config.obs, list(tools), self.config.sim_freq)

    def collector(self, env, sac: SAC) -> LocalCollector:
        """A collector on ``env`` acting with ``sac``'s policy and language features, its
        episodes tagged by this run's embedding table."""
        return LocalCollector(env, self.spec, sac.policy, sac.embeddings, self.table)

    def saved_replay(self) -> ReplayBuffer:
        """The replay this run's trainer saved last: the meta buffer, or a baseline's replay
        (for analyses of what training saw, and adaptation variants that replay it); empty
        when the run saved none (trained with save_buffers off)."""
        learner = Learner(self.learner_spec(), self.learner_spec().training_mode)
        path = self.buffer_path if self.buffer_path.exists() else self.legacy_buffer_path
        if path.exists():
            learner.load_buffer(path)
        return learner.persistent_buffer()

    def trained_sac_state(self, checkpoint: Path | None = None) -> dict:
        """The SAC state of one of this run's checkpoints (default: the best), identity checked."""
        return load_checkpoint(checkpoint or self.best_checkpoint, expect=self.identity)["learner"]["sac"]
