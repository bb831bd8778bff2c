"""Run by tests/test_tune_fanout.py in a process of its own (a simulated cluster must not meet the
test session's local Ray instance): an experiment of two trials on a ``ray.cluster_utils``
cluster of two 2-CPU nodes, each trial needing both CPUs of a node (its driver and one
rollout actor). The node of the first trial that has checkpointed is removed mid-training;
the retry then runs on the node the other trial frees. (A replacement node cannot be added
from the watcher thread: a Ray node installs signal handlers.)

    python tests/cluster_trials.py OUT_DIR
"""

from __future__ import annotations

import sys
import threading
import time
from pathlib import Path

import ray
from ray.cluster_utils import Cluster

from atla_ms.eval.experiment import ExperimentConfig, run_experiment
from atla_ms.eval.records import timing
from atla_ms.eval.trial import trained_iterations


def remove_a_training_node(cluster: Cluster, nodes: list, runs: Path, removed: list) -> None:
    """Wait for a run with two checkpointed iterations still training, then remove its node."""
    deadline = time.time() + 240
    while time.time() < deadline:
        for run_dir in sorted(runs.glob("*")):
            attempts = timing(run_dir).get("attempts", [])
            if attempts and trained_iterations(run_dir) >= 2 and (run_dir / "checkpoints" / "last.pt").is_file():
                node = next(n for n in nodes if n.node_id == attempts[-1]["node"])
                cluster.remove_node(node)
                removed.append((run_dir.name, node.node_id, trained_iterations(run_dir)))
                return
        time.sleep(0.2)


def main(out: Path) -> None:
    cluster = Cluster(
        initialize_head=True,
        head_node_args=dict(num_cpus=0, object_store_memory=100 * 2**20, include_dashboard=False),
    )
    nodes = [cluster.add_node(num_cpus=2, object_store_memory=100 * 2**20) for _ in range(2)]
    ray.init(address=cluster.address, log_to_driver=False)
    exp = ExperimentConfig(
        methods=("at", "sac"),
        seeds=1,
        budget="tiny",
        tools=("hammer", "wrench"),
        test_tools=("crowbar",),
        rollout_workers=1,
        concurrent_runs=2,
        extra=dict(iterations=5),
    )
    removed: list = []
    watcher = threading.Thread(target=remove_a_training_node, args=(cluster, nodes, out / "runs", removed))
    watcher.start()
    run_experiment(exp, out, progress=False)
    watcher.join()
    run, node, at = removed[0]
    print(f"REMOVED {run} {node} {at}")
    ray.shutdown()
    cluster.shutdown()
    print("DONE")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
