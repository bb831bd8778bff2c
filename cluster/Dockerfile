# The image the cluster files name (atla-ms:latest): Debian 12 with Python 3.11, the project
# installed by scripts/setup.sh (Mesa lavapipe from bookworm-backports, the CPU torch build,
# atla-ms and Ray), and the caches a node would otherwise build on first use warmed at build
# time: the embedding table of the default encoder and the low-poly robot meshes.
#
#   docker build -f cluster/Dockerfile -t atla-ms:latest .
#   docker tag atla-ms:latest REGISTRY/atla-ms:latest && docker push REGISTRY/atla-ms:latest
#
# Run directories must live on storage every node mounts (the cluster YAMLs mount /data/runs).
FROM python:3.11-slim-bookworm

ENV DEBIAN_FRONTEND=noninteractive \
    PIP_NO_CACHE_DIR=1 \
    ATLA_MS_VENV=/opt/atla-ms/.venv \
    ATLA_MS_CACHE_DIR=/opt/atla-ms/cache \
    OMP_NUM_THREADS=1 \
    TOKENIZERS_PARALLELISM=false

# Ray's launcher runs commands through bash and expects rsync and ssh on a node; KubeRay's
# probes may use wget; OpenCV (which SAPIEN and ManiSkill import) needs libGL and GLib.
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends \
        bash rsync openssh-client wget libgl1 libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/atla-ms
# The CPU build of torch first, from PyTorch's CPU index: PyPI's default Linux wheel is the
# multi-GB CUDA build. scripts/setup.sh then finds torch 2.13.0 and keeps it.
RUN python3 -m venv "$ATLA_MS_VENV" \
    && "$ATLA_MS_VENV/bin/pip" install -q torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu
COPY . /opt/atla-ms
RUN PYTHON=python3 bash scripts/setup.sh && rm -rf /var/lib/apt/lists/*

ENV PATH=/opt/atla-ms/.venv/bin:$PATH
# Warm the caches: the embedding table (all descriptions, the default encoder) and the
# decimated robot meshes (building a task env makes them, and proves an env builds here).
RUN atla-ms language embed && \
    python -c "from atla_ms.tasks.episode import make_task_env; make_task_env('push', 'rgb').close()" && \
    atla-ms doctor --quiet

CMD ["bash"]
