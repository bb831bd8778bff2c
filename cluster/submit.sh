#!/usr/bin/env bash
# Submit an atla-ms training run to a Ray cluster:
#   cluster/submit.sh --task push --method atla --iterations 1000 --rollout-workers 30
# The cluster's job server: RAY_API_SERVER_ADDRESS (default http://127.0.0.1:8265, e.g. via
# `ray dashboard cluster/aws.yaml`, which tunnels it to this machine).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export RAY_API_SERVER_ADDRESS="${RAY_API_SERVER_ADDRESS:-http://127.0.0.1:8265}"
RAY="${RAY:-$(command -v ray || echo "$ROOT/.venv/bin/ray")}"
cd "$ROOT"
exec "$RAY" job submit --working-dir . --runtime-env cluster/runtime_env.yaml -- atla-ms train "$@"
