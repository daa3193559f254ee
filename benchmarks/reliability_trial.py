"""A hostile and careless user's trial of the command line, counted (issue 12's kinds of trial).

Run: .venv/bin/python benchmarks/reliability_trial.py [--files N] [--kills N] [--seed S]

- malformed scene files: each built-in scene's TOML mutated at random (a value replaced by one of
  another type or out of range, a line dropped or repeated, the text cut, bytes flipped), drawn
  with ``render`` at 16x16 in-process;
- bad command lines: options missing, misspelt, out of range, and outputs that are not files;
- kills: ``render`` of a large image into an existing PNG, killed (SIGKILL) at a random moment;
- threads: two threads drawing on one Renderer, in a child process.

Each outcome is counted as an image, a clear error (exit status 2 and one line naming what is
wrong), a traceback (an exception escaping the command) or a crash (a child killed by a signal
it did not get from us); files left behind are anything in the output folder but the image.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from wgpu_lighting.apps import cli
from wgpu_lighting.scene.files import dumps_scene
from wgpu_lighting.scene.library import scene_names

AWKWARD = ["nan", "inf", "-inf", "-1", "0", "1e400", "10" * 200, '"x"', "true", "[]", "{}", '"../x"', "[" * 50]


def mutate(text: str, rng: random.Random) -> str:
    lines = text.splitlines()
    kind = rng.randrange(5)
    i = rng.randrange(len(lines))
    if kind == 0 and "=" in lines[i]:  # a value of another type or out of range
        key = lines[i].split("=", 1)[0]
        lines[i] = f"{key}= {rng.choice(AWKWARD)}"
    elif kind == 1:  # a line dropped
        del lines[i]
    elif kind == 2:  # a line repeated (a duplicate key)
        lines.insert(i, lines[i])
    elif kind == 3:  # the text cut
        return text[: rng.randrange(len(text))]
    else:  # bytes flipped
        chars = list(text)
        for _ in range(3):
            j = rng.randrange(len(chars))
            chars[j] = chr(rng.randrange(32, 127))
        return "".join(chars)
    return "\n".join(lines) + "\n"


def run_cli(argv: list[str]) -> tuple[str, str]:
    """(outcome, stderr) of one in-process command."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            status = cli.main(argv)
    except SystemExit as exit_:  # argparse's usage errors
        status = exit_.code if isinstance(exit_.code, int) else 2
    except BaseException as error:
        return "traceback", f"{type(error).__name__}: {error}"
    message = err.getvalue().strip()
    if status == 0:
        return "image", message
    # One line, or argparse's usage followed by its one line ``wgpu-lighting render: error: ...``.
    last = message.splitlines()[-1] if message else ""
    one_line = message.count("\n") == 0 or (last.startswith("wgpu-lighting") and ": error: " in last)
    return ("clear error" if status == 2 and one_line and "Traceback" not in message else "unclear"), message


def left_behind(folder: Path, keep: set[str]) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


def trial_files(count: int, rng: random.Random, counts: Counter, examples: dict) -> None:
    names = list(scene_names())
    for _ in range(count):
        with tempfile.TemporaryDirectory() as folder:
            scene_file = Path(folder) / "s.toml"
            scene_file.write_text(mutate(dumps_scene(cli.scene_from_argument(rng.choice(names))), rng))
            out = Path(folder) / "out.png"
            outcome, message = run_cli(["render", str(scene_file), "-o", str(out), "--size", "16x16"])
            counts[f"files: {outcome}"] += 1
            examples.setdefault(f"files: {outcome}", message)
            extra = left_behind(Path(folder), {"s.toml", "out.png"})
            if extra or (outcome != "image" and out.exists()):
                counts["files: files left behind"] += 1


def trial_command_lines(counts: Counter, examples: dict) -> None:
    with tempfile.TemporaryDirectory() as folder:
        fifo = Path(folder) / "fifo"
        os.mkfifo(fifo)
        sub = Path(folder) / "sub"
        sub.mkdir()
        bad = [
            ["render"],
            ["render", "default"],
            ["render", "defualt", "-o", "x.png"],
            ["render", "default", "-o", ""],
            ["render", "default", "-o", str(fifo)],
            ["render", "default", "-o", "/dev/null"],
            ["render", "default", "-o", str(sub)],
            ["render", "default", "-o", "x.gif"],
            ["render", "default", "-o", "x.png", "--size", "0x0"],
            ["render", "default", "-o", "x.png", "--size", "9"],
            ["render", "default", "-o", "x.png", "--size", "99999x99999"],
            ["render", "default", "-o", "x.png", "--msaa", "3"],
            ["render", "default", "-o", "x.png", "--model", "gouraud"],
            ["render", "many_lights:0", "-o", "x.png"],
            ["render", "many_lights:10000000", "-o", "x.png"],
            ["render", "many_lights:x", "-o", "x.png"],
            ["render", "default", "-o", "x.png", "--epsilon", "-1"],
            ["render", "default", "-o", "x.png", "--path", "z"],
            ["render", "no/such/file.toml", "-o", "x.png"],
            ["render", "default", "-o", "x.png", "--backend", "vk"],
            ["compare", "default", "--backends", ""],
            ["compare", "default", "--backends", "wgpu,dx12"],
            ["compare", "default", "--size", "1x"],
            ["scene", "nosuch"],
            ["scene", "default", "-o", str(fifo)],
            ["gallery", "--size", "1"],
            ["gallery", "--figure", "nosuch"],
            ["hardcases", "--case", "nosuch"],
            ["bench-lights", "--counts", "0"],
            ["bench-lights", "--counts", "100000000"],
            ["bench-lights", "--rounds", "0"],
            ["bench-lights", "--paths", "sideways"],
            ["shader", "nosuch"],
            ["shader", "default", "--model", "x"],
            ["nosuchcommand"],
            ["render", "default", "-o", "x.png", "--float", str(fifo)],
        ]
        cwd = os.getcwd()
        os.chdir(folder)
        try:
            for argv in bad:
                outcome, message = run_cli(argv)
                counts[f"command lines: {outcome}"] += 1
                examples.setdefault(f"command lines: {outcome}", f"{argv}: {message}")
            counts["command lines: fifo replaced"] += not fifo.is_fifo()
            counts["command lines: files left behind"] += len(left_behind(Path(folder), {"fifo", "sub"}))
        finally:
            os.chdir(cwd)


def trial_kills(count: int, rng: random.Random, counts: Counter) -> None:
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "out.png"
        out.write_bytes(b"an older image")
        for _ in range(count):
            child = subprocess.Popen(
                [sys.executable, "-m", "wgpu_lighting", "render", "default", "-o", str(out), "--size", "2048x2048"],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
            time.sleep(rng.uniform(0.5, 4.0))
            child.send_signal(signal.SIGKILL)
            child.wait()
            counts["kills"] += 1
            extra = left_behind(Path(folder), {"out.png"})
            counts["kills: files left behind"] += len(extra)
            for name in extra:  # count each leftover once
                (Path(folder) / name).unlink()
            data = out.read_bytes()
            counts["kills: target corrupt"] += not (data == b"an older image" or data.startswith(b"\x89PNG"))


THREADS = """
import threading
from wgpu_lighting.backends.wgpu import Renderer
from wgpu_lighting.scene import get_scene
r = Renderer()
scene = get_scene("lights_all_kinds")
want = r.render(scene, (64, 64))
bad = []
def work():
    for _ in range(100):
        if not (r.render(scene, (64, 64)) == want).all():
            bad.append(1)
threads = [threading.Thread(target=work) for _ in range(2)]
[t.start() for t in threads]
[t.join() for t in threads]
print(len(bad))
"""


def trial_threads(counts: Counter) -> None:
    done = subprocess.run([sys.executable, "-c", THREADS], capture_output=True, text=True, check=False)
    counts["threads: 200 renders, crashes"] += done.returncode < 0
    counts["threads: wrong images"] += int(done.stdout.strip() or 200) if done.returncode == 0 else 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--files", type=int, default=300)
    parser.add_argument("--kills", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    counts: Counter = Counter()
    examples: dict[str, str] = {}
    trial_files(args.files, rng, counts, examples)
    trial_command_lines(counts, examples)
    trial_kills(args.kills, rng, counts)
    trial_threads(counts)
    for key in sorted(counts):
        print(f"{key:40s} {counts[key]}")
    for key in sorted(examples):
        print(f"e.g. {key}: {examples[key][:160]}")


if __name__ == "__main__":
    main()
