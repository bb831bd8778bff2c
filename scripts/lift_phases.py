"""How far lift's training episodes get: reach the table, close the gripper, raise the tool,
succeed. Read from each run's saved replay in the order it was collected (no new episodes),
in tenths of training, so that one can see whether lifting is being learnt and which phase
stops it (docs/results/lift.md quotes it).

    python scripts/lift_phases.py runs/experiments/lift-medium/runs/*-seed?
"""

from __future__ import annotations

import sys

import numpy as np

from atla_ms.learners.run import Run
from atla_ms.tasks.agent import FINGERTIP_BELOW_TCP
from atla_ms.tasks.lift import LIFT, TARGET_HEIGHT

# The lift state vector: qpos 9, qvel 9, controller target pose 7, then the extras in order:
# tcp_pose 7, gripper_closed 1, tool_pose 7 (ManiSkill flattens the observation dict so).
TCP_Z, GRIPPER, TOOL_Z = 27, 32, 35
STATE_SIZE = 40
SUCCESS_BAND = 1 - LIFT.success_fraction  # of the start distance, either side of the target


def phases(episode) -> dict[str, float]:
    state = episode.obs["state"]
    if state.shape[1] != STATE_SIZE:
        raise SystemExit(f"not a lift run with state observations (state of {state.shape[1]}, not {STATE_SIZE})")
    fingertip = state[:, TCP_Z] - FINGERTIP_BELOW_TCP
    closed = np.flatnonzero(state[:, GRIPPER] > 0.5)
    tool_z = state[:, TOOL_Z]
    start, end = tool_z[0], tool_z[-1]
    rose = len(closed) > 0 and state[closed[0] :, TCP_Z].max() - state[closed[0], TCP_Z] > 0.02
    return {
        "lowest fingertip (cm)": 100 * float(fingertip.min()),
        "gripper closed": float(len(closed) > 0),
        "closed at step": float(closed[0]) if len(closed) else np.nan,
        "hand rose 2 cm after": float(rose),
        "tool raised 2 cm": float(tool_z.max() - start > 0.02),
        "success at the end": float(abs(TARGET_HEIGHT - end) <= SUCCESS_BAND * abs(TARGET_HEIGHT - start)),
    }


def main(paths: list[str]) -> None:
    if not paths:
        raise SystemExit("give lift run folders: python scripts/lift_phases.py RUN [RUN ...]")
    keys = None
    for path in paths:
        run = Run.open(path)
        if run.config.task != "lift" or run.config.obs != "state":
            raise SystemExit(
                f"{path} is a {run.config.task} run with {run.config.obs} observations: give lift runs, state"
            )
        episodes = list(run.saved_replay().episodes)
        if not episodes:
            raise SystemExit(f"{path} saved no replay (trained with save_buffers off)")
        rows = [phases(e) for e in episodes]
        keys = keys or list(rows[0])
        print(f"\n{path}: {len(rows)} episodes (the replay's newest)")
        print("| tenth | " + " | ".join(keys) + " |")
        print("|---" * (len(keys) + 1) + "|")
        for tenth, chunk in enumerate(np.array_split(np.arange(len(rows)), 10)):
            means = [np.nanmean([rows[i][k] for i in chunk]) for k in keys]
            print(f"| {tenth + 1} | " + " | ".join(f"{m:.2f}" for m in means) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
