"""The judge's rules as data: the documented table is the code's, the judge names no backend,
keeps no module-level mutable state, and no function of it runs over 60 lines."""

from __future__ import annotations

import ast
import re
from pathlib import Path

from wgpu_lighting.backends import backend_names
from wgpu_lighting.verify import rules

ROOT = Path(__file__).resolve().parents[2]
VERIFY = ROOT / "wgpu_lighting" / "verify"
JUDGE = sorted(VERIFY.glob("*.py"))
MAX_FUNCTION_LINES = 60


def test_the_docs_hold_the_rules_table_made_from_the_rules():
    text = (ROOT / "docs" / "api-differences.md").read_text()
    found = re.search(r"<!-- rules table:[^\n]*-->\n(.*?)\n<!-- end of the rules table -->", text, re.S)
    assert found, "docs/api-differences.md has no rules table between its markers"
    assert found.group(1) == rules.rules_markdown(), "regenerate it with rules.rules_markdown()"


def test_every_rule_says_what_it_excuses_and_where_each_bound_comes_from():
    assert len(set(rules.RULE_NAMES)) == len(rules.RULES)
    for rule in rules.RULES:
        assert rule.excuses.endswith(".") and rule.applies_when and rule.bounds, rule.name
        assert all(bound.measured for bound in rule.bounds), rule.name


def test_a_bound_far_looser_than_what_a_run_needed_is_stale():
    moved = next(rule for rule in rules.RULES if rule.name == "moved-inputs")
    stale = moved.stale({"degrees": 1.0, "relative": 5e-3})
    assert len(stale) == 1 and "MOVED_DEGREES = 8 degrees is stale" in stale[0]
    assert moved.stale({"degrees": 6.0, "relative": 5e-3}) == []


def test_the_judge_names_no_backend():
    names = "|".join(re.escape(name) for name in backend_names())
    pattern = re.compile(rf"(?<![\w.-])({names})(?![\w-])")
    found = [
        f"{path.name}:{number}: {line.strip()}"
        for path in JUDGE
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if pattern.search(line)
    ]
    assert not found, "\n".join(found)


def test_the_judge_keeps_no_module_level_mutable_state():
    mutable = (ast.Dict, ast.List, ast.Set, ast.DictComp, ast.ListComp, ast.SetComp)
    found = []
    for path in JUDGE:
        for node in ast.parse(path.read_text()).body:
            value = node.value if isinstance(node, ast.Assign | ast.AnnAssign) else None
            called = isinstance(value, ast.Call) and getattr(value.func, "id", "") in {"dict", "list", "set"}
            if isinstance(value, mutable) or called:
                found.append(f"{path.name}:{node.lineno}")
    assert not found, found


def test_no_function_of_the_judge_runs_over_60_lines():
    judge = list(JUDGE)
    long = [
        f"{path.name}:{node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for path in judge
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.FunctionDef) and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert not long, long
