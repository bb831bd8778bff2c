"""A trained (or adapted) policy in this process: its episode videos (``atla-ms video``),
its deterministic scores on given starts, and one adaptation with its state kept."""

from __future__ import annotations

from pathlib import Path

from tqdm import tqdm

from atla_ms.eval.evaluation import open_trained_run
from atla_ms.learners.adaptation import PAPER_ROUND_EPISODES, PAPER_ROUNDS, EvaluationPlan, check_rounds
from atla_ms.learners.adaptation_options import AdaptationOptions
from atla_ms.learners.local_adaptation import adapt, sac_from_state
from atla_ms.learners.rollout import obs_arrays
from atla_ms.learners.run import Run
from atla_ms.learners.sac import SAC
from atla_ms.tasks.demo import write_video
from atla_ms.tasks.episode import make_task_env, run_episode
from atla_ms.tools import get_tool


def record_policy(run: Run, sac: SAC, tool: str, path: Path, seed: int = 0) -> tuple[Path, float]:
    """One deterministic episode of ``sac``'s policy with ``tool``, as MP4; returns its return.
    The policy reads the tool's first description."""
    # An rgb policy sees the robot as it was trained to (low-poly); the video shows the same scene.
    meshes = "low" if run.config.obs == "rgb" else "full"
    env = make_task_env(
        run.config.task, run.config.obs, tools=[tool], render=True, sim_freq=run.config.sim_freq, robot_meshes=meshes
    )
    try:
        language = -1 if run.table is None else int(run.table.rows(tool)[0])
        steps = run_episode(
            env,
            lambda frame: sac.act(frame, language, deterministic=True),
            seed,
            observe=lambda obs: obs_arrays(obs, run.spec),
            record=True,
        )
        write_video(steps.frames, Path(path))
    finally:
        env.close()
    return Path(path), steps.episode_return


def adapt_here(
    run: Run,
    state: dict,
    tool: str,
    *,
    iterations: int,
    episodes: int | None,
    seed: int,
    plan: EvaluationPlan | None = None,
    options: AdaptationOptions = AdaptationOptions(),
    prior=None,
):
    """One adaptation in this process, ``iterations`` rounds of ``episodes`` episodes (None: the
    run's episodes per collection), its adapted state kept (what a video or a user's tool
    needs). ``prior``: the run's training replay where ``options`` read it,
    ``prior_replay(run, options)``, which the caller loads (and so checks) before doing any
    other work. A bar over the rounds shows each round's exploration return."""
    env = run.collection_env([tool])
    bar = tqdm(total=iterations, desc=f"adapting to {tool}", unit="round")

    def on_round(exploration_return: float) -> None:
        bar.update(1)
        bar.set_postfix(ret=f"{exploration_return:.2f}")

    try:
        with bar:
            return adapt(
                run, state, tool, env, iterations=iterations, episodes=episodes, seed=seed, keep_state=True,
                plan=plan, options=options, prior=prior, on_round=on_round,
            )  # fmt: skip
    finally:
        env.close()


def video(
    run_dir: Path,
    tool: str,
    out: Path,
    *,
    adapted: bool = False,
    iterations: int = PAPER_ROUNDS,
    seed: int = 0,
    episodes: int = PAPER_ROUND_EPISODES,
) -> tuple[Path, float]:
    get_tool(tool)
    if adapted:
        check_rounds(iterations, episodes)
    run = open_trained_run(run_dir)
    state = run.trained_sac_state()
    if adapted:
        state = adapt_here(run, state, tool, iterations=iterations, episodes=episodes, seed=seed).sac_state
    return record_policy(run, sac_from_state(run, state), tool, out, seed=seed)


def scores(run: Run, state: dict, tool: str, starts: list[tuple[int, int]]) -> list[float]:
    """The returns (the envs' normalised units) of ``state``'s deterministic episodes from ``starts``."""
    sac = sac_from_state(run, state)
    env = run.collection_env([tool])
    try:
        collector = run.collector(env, sac)
        return [float(r) for r, _ in collector.evaluate(tool, starts)]
    finally:
        env.close()
