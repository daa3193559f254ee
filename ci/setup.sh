#!/usr/bin/env bash
# Idempotent set-up on Debian or Ubuntu: system packages when missing, then .venv with the
# package and its test extras. Every other script in ci/ starts by sourcing this one.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# lavapipe (software Vulkan) for wgpu; EGL + Mesa's GL drivers for moderngl's headless context;
# python3-venv because Debian's python3 ships without it.
SYSTEM_PACKAGES=(mesa-vulkan-drivers libegl1 libegl-mesa0 libgl1-mesa-dri)

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

missing=()
for pkg in "${SYSTEM_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
command -v python3 >/dev/null || missing+=(python3)
python3 -c "import venv, ensurepip" 2>/dev/null || missing+=(python3-venv python3-pip)
if [ ${#missing[@]} -gt 0 ]; then
    echo "ci/setup.sh: installing system packages: ${missing[*]}"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "${missing[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
    echo "ci/setup.sh: creating .venv"
    python3 -m venv .venv
fi
# Reinstall only when the project's metadata changed since the last install.
stamp=.venv/.wgpu-lighting-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    echo "ci/setup.sh: installing wgpu-lighting and its test extras into .venv"
    # Some machines' pip configuration names local indexes that may be absent; drop that noise
    # but keep pip's exit status (pipefail).
    .venv/bin/python -m pip install -q --disable-pip-version-check --upgrade pip 2>&1 | { grep -v '^WARNING: Location' || true; }
    .venv/bin/python -m pip install -q --disable-pip-version-check -e '.[test]' 2>&1 | { grep -v '^WARNING: Location' || true; }
    .venv/bin/python -c "import wgpu_lighting, wgpu, moderngl" # fail loudly if the install did not take
    touch "$stamp"
fi
