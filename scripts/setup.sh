#!/usr/bin/env bash
# Set up atla-ms on a fresh Debian machine: a Vulkan driver that works without a GPU,
# a virtual environment with the CPU torch build, and the project with its dev extra.
# Idempotent and non-interactive; run as root or with sudo available.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${ATLA_MS_VENV:-$ROOT/.venv}"
PYTHON="${PYTHON:-python3}"
# The versions the suite last passed with (scripts/freeze_constraints.py); empty: unpinned.
CONSTRAINTS="${ATLA_MS_CONSTRAINTS-$ROOT/constraints.txt}"
export DEBIAN_FRONTEND=noninteractive

log() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] error: %s\n' "$*" >&2; exit 1; }

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@";
    elif command -v sudo >/dev/null 2>&1; then sudo -n "$@";
    else die "need root for '$*': rerun as root or install sudo"; fi
}

# --- 1. Vulkan on CPU: Mesa lavapipe >= 24.3 -----------------------------------------
lavapipe_version() {
    dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null | sed -E 's/^[0-9]+://; s/[^0-9.].*$//'
}
version_ge() { [ "$(printf '%s\n%s\n' "$2" "$1" | sort -V | head -n1)" = "$2" ]; }

setup_vulkan() {
    if ! command -v apt-get >/dev/null 2>&1; then
        log "no apt-get: skipping system packages (install Mesa lavapipe >= 24.3 or a GPU Vulkan driver yourself)"
        return
    fi
    local have; have="$(lavapipe_version || true)"
    if [ -n "$have" ] && version_ge "$have" 24.3 && dpkg -s libvulkan1 >/dev/null 2>&1; then
        log "mesa-vulkan-drivers $have already installed"
        return
    fi
    local codename; codename="$(. /etc/os-release && echo "${VERSION_CODENAME:-}")"
    as_root apt-get update -qq
    if [ "$codename" = "bookworm" ]; then
        # Debian 12 ships Mesa 22.3, whose lavapipe SAPIEN cannot use; backports has 25.x.
        if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
            log "adding bookworm-backports"
            echo "deb http://deb.debian.org/debian bookworm-backports main" |
                as_root tee /etc/apt/sources.list.d/atla-ms-backports.list >/dev/null
            as_root apt-get update -qq
        fi
        as_root apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers libvulkan1 >/dev/null
    else
        as_root apt-get install -y -qq mesa-vulkan-drivers libvulkan1 >/dev/null
    fi
    have="$(lavapipe_version || true)"
    version_ge "${have:-0}" 24.3 || die "mesa-vulkan-drivers is ${have:-missing}; need >= 24.3 (Debian 12: enable bookworm-backports)"
    log "mesa-vulkan-drivers $have installed"
}

# --- 2. Python environment -------------------------------------------------------------
setup_python() {
    if [ ! -x "$VENV/bin/python" ]; then
        log "creating $VENV"
        "$PYTHON" -m venv "$VENV"
    fi
    pip_install() {
        # Drop pip's noise about unreachable local index folders some machines configure.
        { "$VENV/bin/python" -m pip install -q --disable-pip-version-check "$@" 2>&1 1>&3 |
            { grep -v "is ignored: it is neither a file nor a directory" >&2 || true; }; } 3>&1
    }
    # torch first: a plain requirement resolved by pip could pull a multi-GB CUDA build.
    local torch_version=2.13.0  # constraints.txt pins the same (a test checks)
    if ! "$VENV/bin/python" -c "import torch, sys; sys.exit(torch.__version__.split('+')[0] != '$torch_version')" 2>/dev/null; then
        log "installing torch==$torch_version (CPU build)"
        pip_install "torch==$torch_version"
    fi
    local pins=()
    if [ -n "$CONSTRAINTS" ]; then
        [ -f "$CONSTRAINTS" ] || die "constraints file $CONSTRAINTS not found: set ATLA_MS_CONSTRAINTS= to install unpinned"
        pins=(-c "$CONSTRAINTS")
        log "installing atla-ms[dev] with the tested versions in $CONSTRAINTS"
    else
        log "installing atla-ms[dev], unpinned"
    fi
    pip_install ${pins[@]+"${pins[@]}"} -e "$ROOT[dev]"  # (the guard: bash < 4.4 calls an empty array unset)
}

# --- 3. Check rendering ----------------------------------------------------------------
check_render() {
    log "checking that SAPIEN can create a render system"
    "$VENV/bin/atla-ms" doctor --quiet || die "rendering is unavailable: see the message above"
}

setup_vulkan
setup_python
check_render
log "done: activate with 'source $VENV/bin/activate'"
