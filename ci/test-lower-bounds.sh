#!/usr/bin/env bash
# Runs the test suite against the lowest versions pyproject.toml admits, in a separate venv
# (.venv-min), so the lower bounds we publish are ones we have seen pass.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash ci/setup.sh  # system packages
# Read the ">=X" bounds (and "==X" pins) straight from pyproject.toml so this list cannot drift from it.
mapfile -t pins < <(.venv/bin/python - <<'PY'
import re, tomllib
project = tomllib.load(open("pyproject.toml", "rb"))["project"]
for req in project["dependencies"] + project["optional-dependencies"]["test"]:
    name, low = re.match(r"([A-Za-z0-9_.-]+)\s*[>=]=\s*([0-9.]+)", req).groups()
    print(f"{name}=={low}")
PY
)
[ -x .venv-min/bin/python ] || python3 -m venv .venv-min
echo "ci/test-lower-bounds.sh: installing ${pins[*]}"
.venv-min/bin/python -m pip install -q --disable-pip-version-check "${pins[@]}" 2>&1 | { grep -v '^WARNING: Location' || true; }
.venv-min/bin/python -m pip install -q --disable-pip-version-check --no-deps -e . 2>&1 | { grep -v '^WARNING: Location' || true; }
.venv-min/bin/python -m pip list 2>/dev/null | grep -iE "^(wgpu|numpy|trimesh|pillow|moderngl|tomli.w|flip.evaluator|pygments|pytest|hypothesis) "
# tests/code checks the code itself (ruff, mypy against the installed packages' type stubs, the
# import contract): ci/test.sh runs it on the current versions; here only behaviour is tested.
exec .venv-min/bin/python -m pytest -q --ignore tests/code "$@"
