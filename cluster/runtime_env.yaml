# Runtime environment for `ray job submit --runtime-env cluster/runtime_env.yaml`.
# The nodes already have the project installed by scripts/setup.sh; this only ships the
# working tree and keeps big local folders out of the upload.
excludes: [".venv", ".git", "runs", "docs", "*.mp4", "*.png"]
env_vars:
  OMP_NUM_THREADS: "1"
  TOKENIZERS_PARALLELISM: "false"
