#!/usr/bin/env bash
# Idempotent set-up on Debian or Ubuntu: system packages when missing, then .venv with the
# package, every extra and the test tools. Every other script in ci/ starts by sourcing this one.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# lavapipe (software Vulkan) for wgpu; EGL + Mesa's GL drivers for moderngl's headless context;
# libopengl0 (GLVND's libOpenGL) for PyOpenGL, which the fixed-function backend draws through;
SYSTEM_PACKAGES=(mesa-vulkan-drivers libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0)
# chromium for the browser backends (WebGPU through Dawn on SwiftShader, WebGL2 through ANGLE),
# which Playwright drives: its own browser download is not used, so the distribution's is needed.
# Debian packages it; Ubuntu's "chromium" is a snap, which a container cannot run.
BROWSER_PACKAGE=chromium

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

apt_install() {
    echo "ci/setup.sh: installing system packages: $*"
    if [ -z "${apt_updated:-}" ]; then as_root apt-get update -qq; apt_updated=1; fi
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "$@" >/dev/null
}

# wgpu 0.32 needs Python 3.11 or newer: Debian 12 and Ubuntu 24.04 ship it as python3; Ubuntu
# 22.04's python3 is 3.10, and there python3.11 comes from the distribution.
find_python() {
    local candidate
    for candidate in python3 python3.13 python3.12 python3.11; do
        if command -v "$candidate" >/dev/null &&
            "$candidate" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
            echo "$candidate"
            return 0
        fi
    done
    return 1
}

missing=()
for pkg in "${SYSTEM_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
command -v python3 >/dev/null || missing+=(python3)
[ ${#missing[@]} -eq 0 ] || apt_install "${missing[@]}"

browser_present() {
    [ -n "${WGPU_LIGHTING_CHROMIUM:-}" ] || command -v chromium >/dev/null || command -v chromium-browser >/dev/null
}
if ! browser_present; then
    if [ -z "${apt_updated:-}" ]; then as_root apt-get update -qq; apt_updated=1; fi
    if apt-cache show "$BROWSER_PACKAGE" 2>/dev/null | grep -q '^Filename:'; then
        apt_install "$BROWSER_PACKAGE"
    else
        echo "ci/setup.sh: warning: no $BROWSER_PACKAGE package here; the browser backends and the page" \
            "tests need a Chromium (set WGPU_LIGHTING_CHROMIUM to its executable)" >&2
    fi
fi

python=$(find_python) || { apt_install python3.11 python3.11-venv; python=python3.11; }
# Debian's Python ships without venv and ensurepip; they come as python3.X-venv.
if [ ! -x .venv/bin/python ] && ! "$python" -c "import venv, ensurepip" 2>/dev/null; then
    apt_install "$("$python" -c 'import sys; print("python%d.%d-venv" % sys.version_info[:2])')"
fi

if [ ! -x .venv/bin/python ]; then
    echo "ci/setup.sh: creating .venv with $("$python" --version)"
    "$python" -m venv .venv
fi
# Reinstall only when the project's metadata changed since the last install.
stamp=.venv/.wgpu-lighting-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
    echo "ci/setup.sh: installing wgpu-lighting with every extra and the test tools into .venv"
    # Some machines' pip configuration names local indexes that may be absent; drop that noise
    # but keep pip's exit status (pipefail).
    .venv/bin/python -m pip install -q --disable-pip-version-check --upgrade pip 2>&1 | { grep -v '^WARNING: Location' || true; }
    .venv/bin/python -m pip install -q --disable-pip-version-check -e '.[all,test]' 2>&1 | { grep -v '^WARNING: Location' || true; }
    .venv/bin/python -c "import wgpu_lighting, wgpu, pyglm, moderngl, OpenGL, playwright, pygments, nbclient" # fail loudly if the install did not take
    touch "$stamp"
fi

# TypeScript's compiler checks the shipped JavaScript (tests/code/test_javascript.py runs
# `tsc --checkJs`); the tests need it, the package never does, so it lives under .venv, pinned
# with WebGPU's type declarations, and is installed from npm only when missing or of another pin.
TYPESCRIPT_PACKAGES=(typescript@5.9.3 @webgpu/types@0.1.74)
typescript_folder=.venv/typescript
typescript_stamp=$typescript_folder/.installed
if [ ! -x "$typescript_folder/node_modules/.bin/tsc" ] || [ "$(cat "$typescript_stamp" 2>/dev/null)" != "${TYPESCRIPT_PACKAGES[*]}" ]; then
    command -v npm >/dev/null || apt_install nodejs npm
    echo "ci/setup.sh: installing ${TYPESCRIPT_PACKAGES[*]} from npm into $typescript_folder"
    mkdir -p "$typescript_folder"
    (cd "$typescript_folder" && npm install --no-audit --no-fund --no-save --silent "${TYPESCRIPT_PACKAGES[@]}")
    echo "${TYPESCRIPT_PACKAGES[*]}" >"$typescript_stamp"
fi
