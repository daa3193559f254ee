"""The memory ``render`` and ``compare`` take for their image size (issue 25): the maximum resident
set of each command at each size, from ``/usr/bin/time -v`` (GNU time) in a fresh process, and
its bytes a pixel, against what ``apps/memory_budget.py`` estimates before it draws. The
estimate must stay above every measured peak, or a size it lets through may not fit.

Run: .venv/bin/python benchmarks/memory_peaks.py [--sizes 16,1024,2048] [--render-sizes 16,4096,8192]
     [--scene default]

A size whose estimate is above the memory available now is skipped, as the command itself would
refuse it.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile

from wgpu_lighting.apps import memory_budget

CLI = [sys.executable, "-m", "wgpu_lighting.apps.cli"]


def peak_bytes(argv: list[str]) -> int:
    """The maximum resident set of one command, in bytes."""
    done = subprocess.run(["/usr/bin/time", "-v", *CLI, *argv], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}): {done.stderr.strip().splitlines()[-1:]}")
    found = re.search(r"Maximum resident set size \(kbytes\): (\d+)", done.stderr)
    if found is None:
        raise SystemExit("GNU time printed no maximum resident set size (is /usr/bin/time GNU time?)")
    return int(found.group(1)) * 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="16,1024,2048", help="compare's square sizes")
    parser.add_argument("--render-sizes", default="16,4096,8192", help="render's square sizes")
    parser.add_argument("--scene", default="default")
    args = parser.parse_args()
    limit, source = memory_budget.budget()
    print(f"budget: {limit / 1e9:.2f} GB ({source})")
    print(f"{'command':<8} {'size':>11} {'peak GB':>8} {'B/pixel':>8} {'estimate GB':>12}")
    with tempfile.TemporaryDirectory() as folder:
        for command, sizes in (("compare", args.sizes), ("render", args.render_sizes)):
            for side in (int(s) for s in sizes.split(",")):
                estimate = memory_budget.estimate(command, (side, side))
                if estimate > limit:
                    print(f"{command:<8} {side:>5}x{side:<5} skipped: its estimate, {estimate / 1e9:.2f} GB, is over")
                    continue
                argv = [command, args.scene, "--size", f"{side}x{side}"]
                if command == "render":
                    argv += ["-o", os.path.join(folder, "out.png")]
                peak = peak_bytes(argv)
                flag = "" if estimate >= peak else "  <- the estimate is below the peak"
                print(
                    f"{command:<8} {side:>5}x{side:<5} {peak / 1e9:8.2f} {peak / side**2:8.0f} "
                    f"{estimate / 1e9:12.2f}{flag}"
                )


if __name__ == "__main__":
    main()
