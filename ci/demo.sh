#!/usr/bin/env bash
# The README's main command: set up (idempotently), then render the lecture gallery into
# out/gallery: every figure through WebGPU and OpenGL, cross-checked. Open out/gallery/index.html.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash ci/setup.sh
exec .venv/bin/wgpu-lighting gallery --out out/gallery "$@"
