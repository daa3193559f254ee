#!/usr/bin/env bash
# The README's test command: set up (idempotently), then run the whole test suite.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash ci/setup.sh
exec .venv/bin/python -m pytest "$@"
