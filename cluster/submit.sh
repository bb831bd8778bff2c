#!/usr/bin/env bash
# Submit atla-ms work to a Ray cluster as one Ray job: a training run, or a whole experiment
# whose runs fan out as Ray Tune trials.
#   cluster/submit.sh train --task push --method atla --iterations 1000 --rollout-workers 30
#   cluster/submit.sh experiment --task push --budget paper --rollout-workers 8 \
#       --concurrent-runs 12 --out /data/runs/experiments/push-paper
# (A first argument that is an option means "train", as before.) Run directories and --out
# must be on storage every node mounts.
# The cluster's job server: RAY_API_SERVER_ADDRESS (default http://127.0.0.1:8265, e.g. via
# `ray dashboard cluster/aws.yaml`, which tunnels it to this machine).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export RAY_API_SERVER_ADDRESS="${RAY_API_SERVER_ADDRESS:-http://127.0.0.1:8265}"
RAY="${RAY:-$(command -v ray || echo "$ROOT/.venv/bin/ray")}"
cd "$ROOT"
COMMAND=train
case "${1:-}" in
    train|experiment) COMMAND="$1"; shift ;;
    -*|"") ;;
    *) echo "usage: cluster/submit.sh [train|experiment] OPTIONS... (not '$1')" >&2; exit 2 ;;
esac
if [ "$COMMAND" = experiment ] && [[ " $* " != *" --out "* ]]; then
    # The job runs in a temporary copy of the working tree: a relative default would vanish.
    echo "cluster/submit.sh experiment needs --out PATH on storage every node mounts" >&2
    exit 2
fi
exec "$RAY" job submit --working-dir . --runtime-env cluster/runtime_env.yaml -- atla-ms "$COMMAND" "$@"
