"""Episode videos of a trained (or adapted) policy, and the one-command path from a user's
own mesh to an adapted policy."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from atla_ms.eval.protocol import Curve, _open_run


def record_policy(trainer, sac, tool: str, path: Path, seed: int = 0) -> tuple[Path, float]:
    """One deterministic episode of ``sac``'s policy with ``tool``, as MP4; returns its return."""
    import gymnasium as gym

    from atla_ms.learners.rollout import obs_arrays
    from atla_ms.tasks import TASKS
    from atla_ms.tasks.demo import _frame, _write_video

    env = gym.make(
        f"atla_ms.tasks:{TASKS[trainer.config.task][0]}",
        obs_mode=trainer.config.obs,
        tools=[tool],
        render_mode="rgb_array",
    )
    try:
        obs, _ = env.reset(seed=seed)
        rows = None if trainer.table is None else trainer.table.rows(tool)
        language = -1 if rows is None else int(rows[0])
        frames, total = [_frame(env)], 0.0
        while True:
            action = sac.act(obs_arrays(obs, trainer.spec), language, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            frames.append(_frame(env))
            if bool(terminated) or bool(truncated):
                break
        _write_video(frames, Path(path))
    finally:
        env.close()
    return Path(path), total


def video(
    run_dir: Path, tool: str, out: Path, adapted: bool = False, iterations: int = 10, seed: int = 0
) -> tuple[Path, float]:
    from atla_ms.learners.adaptation import adapt, sac_from_state, trained_sac_state
    from atla_ms.tools import get_tool

    get_tool(tool)
    trainer, best = _open_run(Path(run_dir))
    try:
        state = trained_sac_state(trainer, best)
        if adapted:
            state = adapt(trainer, state, tool, iterations=iterations, seed=seed, keep_state=True).sac_state
        return record_policy(trainer, sac_from_state(trainer, state), tool, out, seed=seed)
    finally:
        trainer.close()


@dataclass
class UserToolResult:
    tool: str
    curve: Curve
    checkpoint: Path
    plot: Path
    before: Path
    after: Path
    before_return: float
    after_return: float


def adapt_user_tool(
    run_dir: Path,
    mesh: Path,
    descriptions: list[str],
    name: str | None = None,
    scale: float = 1.0,
    mass: float = 0.3,
    iterations: int = 10,
    seed: int = 0,
    out: Path | None = None,
) -> UserToolResult:
    """Import ``mesh`` as a tool with its descriptions, embed them, adapt the meta-trained
    policy to it, and save the adapted checkpoint, its reward curve and before/after videos."""
    from atla_ms.eval.report import plot_curves
    from atla_ms.language.corpus import LanguageError, add_free_descriptions, user_corpus_dir
    from atla_ms.learners.adaptation import adapt, sac_from_state, trained_sac_state
    from atla_ms.learners.checkpoint import save_checkpoint
    from atla_ms.learners.trainer import build_language
    from atla_ms.tools.importer import import_mesh

    texts = [d.strip() for d in descriptions if d and d.strip()]
    if not texts:
        raise LanguageError("give at least one non-empty --describe: a sentence or two about the tool's shape and use")
    name = name or Path(mesh).stem.lower().replace(" ", "-").replace("_", "-")
    trainer, best = _open_run(Path(run_dir))  # fails on a bad run before anything is imported
    try:
        tool = import_mesh(mesh, name, scale=scale, mass=mass, split="test")
        add_free_descriptions(tool.name, texts, user_corpus_dir())
        if trainer.table is not None:
            table = build_language(trainer.config, trainer.method, [*trainer.tools, tool.name], progress=False)
            if table.dim != trainer.table.dim:
                raise LanguageError(f"the new table is {table.dim}-d, the run's {trainer.table.dim}-d")
            trainer.table = table
        out = Path(out or Path(run_dir) / "adapted" / tool.name)
        out.mkdir(parents=True, exist_ok=True)
        trained = trained_sac_state(trainer, best)
        before, before_return = record_policy(
            trainer, sac_from_state(trainer, trained), tool.name, out / "before.mp4", seed=seed
        )
        result = adapt(trainer, trained, tool.name, iterations=iterations, seed=seed, keep_state=True)
        checkpoint = save_checkpoint(
            out / "adapted.pt",
            {"identity": trainer.identity, "tool": tool.name, "sac": result.sac_state, "returns": result.returns},
        )
        after, after_return = record_policy(
            trainer, sac_from_state(trainer, result.sac_state), tool.name, out / "after.mp4", seed=seed
        )
        curve = Curve(trainer.method.name, trainer.config.seed, seed, tool.name, result.returns, result.successes)
        plot = plot_curves(out / "curve.png", [curve], f"adapting to {tool.name}")
        return UserToolResult(tool.name, curve, checkpoint, plot, before, after, before_return, after_return)
    finally:
        trainer.close()
