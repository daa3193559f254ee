#!/usr/bin/env bash
# The README's main command: set up (idempotently), then render the default scene into out/.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash ci/setup.sh
mkdir -p out
.venv/bin/wgpu-lighting render default -o out/default.png "$@"
echo "ci/demo.sh: wrote out/default.png"
