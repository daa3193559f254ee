"""Every built-in scene's cross-check verdict and figures, as JSON: run once on a source tree
before a change and once after, then diff the two, so "the same verdicts as before" is measured
on every scene and backend rather than assumed.

    python benchmarks/verdicts.py --tree /path/to/old/checkout > before.json
    python benchmarks/verdicts.py > after.json
    python benchmarks/verdicts.py --diff before.json after.json

Each scene is judged in its own form, per vertex and per pixel, at 1 and 4 samples, by
``crosscheck`` with the backends given (default: wgpu, moderngl, wgpu-gl; fixed-function joins
the per-vertex forms it can draw). ``--tree`` puts that tree's ``wgpu_lighting`` first on
sys.path (the installed one is an editable finder, consulted after sys.path).
"""

from __future__ import annotations

import argparse
import json
import sys

FORMS = ("own", "per_vertex", "per_pixel")


def collect(backends: list[str], size: tuple[int, int], samples: list[int]) -> dict:
    from wgpu_lighting.scene.library import get_scene, scene_names
    from wgpu_lighting.verify import crosscheck as cc

    out: dict = {}
    for name in scene_names():
        for form in FORMS:
            scene = get_scene(name)
            if form != "own":
                if scene.lighting.frequency == form:
                    continue
                scene = scene.with_lighting(frequency=form)
            for msaa in samples:
                chosen = list(backends)
                if scene.lighting.frequency == "per_vertex" and scene.lighting.model in ("lambert", "blinn_phong"):
                    chosen.append("fixed-function")
                report = cc.crosscheck(scene, backends=chosen, size=size, msaa=msaa)
                data = report.to_dict()
                figures = {label: round(c["max_abs_255"], 3) for label, c in data["pairs"].items() if c is not None}
                figures.update(
                    {
                        f"{b} vs reference": round(run["vs_reference"]["max_abs_255"], 3)
                        for b, run in data["backends"].items()
                        if run["vs_reference"] is not None
                    }
                )
                out[f"{name}/{form}/x{msaa}"] = {
                    "passed": report.passed,
                    "failures": len(report.failures),
                    "max_255": figures,
                    "gbuffer_source": {b: run["gbuffer_source"] for b, run in data["backends"].items()},
                    # pixels each rule of the judge excused, summed over the form's comparisons
                    # (a tree from before the rules has none)
                    "excused": _excused(data.get("accounts", {})),
                    "stale": data.get("stale_bounds", []),
                    "needed": data.get("needed", {}),
                }
    return out


def _excused(accounts: dict) -> dict[str, int]:
    total: dict[str, int] = {}
    for account in accounts.values():
        for rule, count in account["excused"].items():
            total[rule] = total.get(rule, 0) + count
    return total


def rule_totals(after: dict) -> dict[str, int]:
    """Each rule's excused pixels summed over every form of a run."""
    total: dict[str, int] = {}
    for form in after.values():
        for rule, count in form.get("excused", {}).items():
            total[rule] = total.get(rule, 0) + count
    return total


def diff(before: dict, after: dict) -> int:
    changed = 0
    for key in sorted(set(before) | set(after)):
        a, b = before.get(key), after.get(key)
        if a is None or b is None:
            print(f"{key}: only in {'after' if a is None else 'before'}")
            changed += 1
            continue
        if a["passed"] != b["passed"] or a["gbuffer_source"] != b["gbuffer_source"]:
            print(
                f"{key}: verdict {a['passed']} -> {b['passed']}, sources {a['gbuffer_source']} -> {b['gbuffer_source']}"
            )
            changed += 1
        moved = {k: (a["max_255"].get(k), v) for k, v in b["max_255"].items() if a["max_255"].get(k) != v}
        if moved:
            print(f"{key}: figures moved {moved}")
            changed += 1
    print(f"{len(after)} forms, {changed} changed")
    totals = rule_totals(after)
    if totals:
        print("pixels excused by each rule, over every form: " + ", ".join(f"{r} {n}" for r, n in totals.items()))
    return 1 if changed else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tree", help="a source tree whose wgpu_lighting to judge with")
    parser.add_argument("--backends", default="wgpu,moderngl,wgpu-gl")
    parser.add_argument("--size", default="128x96")
    parser.add_argument("--samples", default="1,4")
    parser.add_argument("--diff", nargs=2, metavar=("BEFORE", "AFTER"))
    args = parser.parse_args()
    if args.diff:
        with open(args.diff[0]) as a, open(args.diff[1]) as b:
            return diff(json.load(a), json.load(b))
    if args.tree:
        sys.path.insert(0, args.tree)
    import wgpu_lighting

    print(f"judging with {wgpu_lighting.__file__}", file=sys.stderr)
    width, height = (int(v) for v in args.size.split("x"))
    result = collect(args.backends.split(","), (width, height), [int(s) for s in args.samples.split(",")])
    json.dump(result, sys.stdout, indent=1, sort_keys=True)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
