#!/usr/bin/env bash
# The README's test command: set up (idempotently), then run the whole test suite, spread over
# pytest-xdist worker processes (each with its own wgpu device and its own Chromium).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash ci/setup.sh

cores=$(nproc)
# One worker per core. Measured on the 2-core machine class (issue 28, the whole suite of 3,379
# tests, the machine otherwise quiet): 1 process 346 s, 2 workers 250 s, 3 workers 269 s (a third
# worker oversubscribes the cores: 3 rasterizing threads and their Chromiums on 2).
# WGPU_LIGHTING_TEST_WORKERS overrides it (1 runs the suite in this process).
workers=${WGPU_LIGHTING_TEST_WORKERS:-$cores}
# lavapipe and llvmpipe start a rasterizer thread per core in every process: workers times
# threads at most the cores, or the workers' threads fight over them.
export LP_NUM_THREADS=${LP_NUM_THREADS:-$((cores / workers > 0 ? cores / workers : 1))}
if [ "$workers" -le 1 ]; then
    exec .venv/bin/python -m pytest "$@"
fi
# loadgroup: tests are handed out one by one, except a module marked xdist_group, whose tests
# share a costly module fixture (a venv, a gallery build) and so go to one worker together.
exec .venv/bin/python -m pytest -n "$workers" --dist loadgroup "$@"
