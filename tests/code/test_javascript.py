"""The shipped JavaScript (the browser backends' twins and the live page) checked by TypeScript's
compiler: every file opts in with ``// @ts-check``, and ``tsc --checkJs`` reads them together, as
the pages load them (classic scripts sharing the page's globals), against the DOM's and WebGPU's
declarations. ci/setup.sh installs tsc and @webgpu/types under .venv; the package never needs them."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = sorted((ROOT / "wgpu_lighting").rglob("*.js"))
TYPESCRIPT = ROOT / ".venv" / "typescript" / "node_modules"


def test_every_shipped_script_opts_in_to_the_check():
    assert len(SCRIPTS) >= 8, SCRIPTS
    unchecked = [
        str(p.relative_to(ROOT)) for p in SCRIPTS if p.read_text(encoding="utf-8").splitlines()[0] != "// @ts-check"
    ]
    assert not unchecked, f"first line is not // @ts-check: {unchecked}"


def test_tsc_finds_no_type_error_in_the_shipped_scripts():
    tsc = TYPESCRIPT / ".bin" / "tsc"
    assert tsc.exists(), f"{tsc} is missing: bash ci/setup.sh installs TypeScript"
    command = [
        str(tsc),
        *("--noEmit", "--allowJs", "--checkJs", "--skipLibCheck", "--pretty", "false"),
        *("--target", "es2022", "--lib", "es2022,dom,dom.iterable"),
        # WebGPU is not in TypeScript's DOM library yet: its declarations come from @webgpu/types
        *("--types", "@webgpu/types", "--typeRoots", str(TYPESCRIPT)),
        *map(str, SCRIPTS),
    ]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, f"tsc found errors:\n{done.stdout}{done.stderr}"


def test_tsc_catches_a_type_error(tmp_path):
    # the check can fail: a script calling a method that a string does not have
    broken = tmp_path / "broken.js"
    broken.write_text('// @ts-check\n"use strict";\nconst size = "12";\nsize.toFixed(2);\n', encoding="utf-8")
    tsc = TYPESCRIPT / ".bin" / "tsc"
    done = subprocess.run(
        [str(tsc), "--noEmit", "--allowJs", "--checkJs", "--pretty", "false", str(broken)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode != 0 and "toFixed" in done.stdout, done.stdout
