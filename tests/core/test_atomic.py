"""Output files are written whole or not at all, with the mode a plain open() would give; only
over a regular file; in the format the extension names; and a kill leaves no temporary behind."""

import errno
import os
import re
import signal
import stat
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from wgpu_lighting import atomic
from wgpu_lighting.errors import SceneError


def test_a_png_is_written_whole_and_readable_by_others(tmp_path):
    path = atomic.write_png(tmp_path / "sub" / "a.png", np.full((3, 5, 4), 200, np.uint8))
    assert np.asarray(Image.open(path)).shape == (3, 5, 4)
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(path).st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in path.parent.iterdir()] == ["a.png"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "report.json"
    target.write_text("old")

    def fail(file):
        file.write(b"half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic.write_with(target, fail)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.json"]


def test_a_float_image_is_refused_rather_than_wrapped(tmp_path):
    with pytest.raises(TypeError, match="uint8"):
        atomic.write_png(tmp_path / "f.png", np.zeros((2, 2, 4), np.float32))
    assert not list(tmp_path.iterdir())


def test_an_image_of_the_wrong_shape_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match=r"HxW, HxWx3 or HxWx4 image, got shape \(2, 2, 2\)"):
        atomic.write_png(tmp_path / "two.png", np.zeros((2, 2, 2), np.uint8))
    assert not list(tmp_path.iterdir())


# --- What a target may be (issue 12, items 2, 5 and 8) ------------------------------------------

UNNAMED_AND_NAMED = pytest.mark.parametrize(
    "unnamed", [pytest.param(True, id="O_TMPFILE"), pytest.param(False, id="named temporary")]
)
"""Each write test runs with Linux's unnamed temporary files and with the portable fallback."""


@pytest.fixture
def temporaries(monkeypatch, request):
    unnamed = request.node.callspec.params["unnamed"]
    if unnamed and not atomic._UNNAMED_FILES:
        pytest.skip("no O_TMPFILE here")
    monkeypatch.setattr(atomic, "_UNNAMED_FILES", unnamed)


@UNNAMED_AND_NAMED
def test_an_existing_file_is_replaced_keeping_its_mode(tmp_path, unnamed, temporaries):
    target = tmp_path / "a.txt"
    target.write_text("old")
    target.chmod(0o640)
    atomic.write_text(target, "new")
    assert target.read_text() == "new" and target.stat().st_mode & 0o777 == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_a_fifo_is_refused_by_name_and_kept(tmp_path):
    fifo = tmp_path / "out.png"
    os.mkfifo(fifo)
    with pytest.raises(FileExistsError, match="is a FIFO, not a regular file; refusing to replace it") as caught:
        atomic.write_png(fifo, np.zeros((2, 2, 4), np.uint8))
    assert caught.value.filename == str(fifo)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert [p.name for p in tmp_path.iterdir()] == ["out.png"]


def test_a_link_to_a_fifo_is_refused_and_a_link_to_a_file_is_not(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "to-fifo").symlink_to("fifo")
    with pytest.raises(FileExistsError, match="FIFO"):
        atomic.write_text(tmp_path / "to-fifo", "x")
    (tmp_path / "file").write_text("old")
    (tmp_path / "to-file").symlink_to("file")
    atomic.write_text(tmp_path / "to-file", "new")
    assert (tmp_path / "to-file").read_text() == "new"


def test_a_character_device_is_refused_before_any_file_operation(monkeypatch):
    def no_file_operation(*args, **kwargs):
        raise AssertionError("atomic went on to write although the target is a device")

    # the refusal must come first; these guards keep /dev/null safe even if it did not
    for name in ("open", "replace", "link", "rename", "mkdir"):
        monkeypatch.setattr(atomic.os, name, no_file_operation)
    with pytest.raises(FileExistsError, match="is a character device, not a regular file") as caught:
        atomic.write_bytes("/dev/null", b"png")
    monkeypatch.undo()
    assert caught.value.filename == "/dev/null"
    assert stat.S_ISCHR(os.lstat("/dev/null").st_mode)


def test_a_folder_target_is_named_not_a_temporary(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(IsADirectoryError) as caught:
        atomic.write_text(tmp_path / "d", "x")
    assert caught.value.filename == str(tmp_path / "d") and ".tmp" not in str(caught.value)
    assert [p.name for p in tmp_path.iterdir()] == ["d"]


@UNNAMED_AND_NAMED
def test_an_error_while_writing_names_the_target(tmp_path, unnamed, temporaries):
    target = tmp_path / "big.png"

    def disk_full(file):
        raise OSError(errno.ENOSPC, "No space left on device", getattr(file, "name", None))

    with pytest.raises(OSError, match="No space left on device") as caught:
        atomic.write_with(target, disk_full)
    assert caught.value.filename == str(target)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(("name", "message"), [("", "'' is not a file name"), ("a\0b", "holds a NUL character")])
def test_an_empty_name_or_a_nul_is_refused_by_name(tmp_path, monkeypatch, name, message):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OSError, match=message):
        atomic.write_text(name, "x")
    assert not list(tmp_path.iterdir())


# --- Kills leave nothing behind (item 9) --------------------------------------------------------

CHILD = """
import os, signal, sys, time
from wgpu_lighting import atomic

atomic._UNNAMED_FILES = sys.argv[2] == "unnamed"
in_rename = sys.argv[3] == "in-rename"
if in_rename:  # killed between giving the data a temporary name and renaming it over the target
    atomic.os.replace = lambda *args: os.kill(os.getpid(), signal.SIGKILL)

def write(file):
    file.write(b"x" * (8 << 20))
    file.flush()
    print("writing", flush=True)
    if not in_rename:
        time.sleep(60)  # killed here, mid-write

atomic.write_with(sys.argv[1], write)
"""


@UNNAMED_AND_NAMED
@pytest.mark.parametrize("existing", [False, True], ids=["new target", "existing target"])
def test_a_kill_mid_write_leaves_no_temporary(tmp_path, unnamed, existing, temporaries):
    target = tmp_path / "out.png"
    if existing:
        target.write_bytes(b"old")
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(target), "unnamed" if unnamed else "named", "mid-write"],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None and child.stdout.readline() == "writing\n"
        child.send_signal(signal.SIGKILL)
    finally:
        child.wait(30)
    if unnamed:  # the kernel freed the unnamed file
        assert [p.name for p in tmp_path.iterdir()] == (["out.png"] if existing else [])
    atomic.write_bytes(target, b"new")  # a named temporary the kill left is removed by the next write
    assert [p.name for p in tmp_path.iterdir()] == ["out.png"] and target.read_bytes() == b"new"


@UNNAMED_AND_NAMED
def test_a_kill_in_the_rename_step_is_cleaned_up_by_the_next_write(tmp_path, unnamed, temporaries):
    target = tmp_path / "out.png"
    target.write_bytes(b"old")
    child = subprocess.run(
        [sys.executable, "-c", CHILD, str(target), "unnamed" if unnamed else "named", "in-rename"],
        capture_output=True,
        timeout=60,
    )
    assert child.returncode == -signal.SIGKILL
    left = sorted(p.name for p in tmp_path.iterdir())
    assert len(left) == 2 and left[0].startswith(".out.png.") and target.read_bytes() == b"old"
    atomic.write_bytes(target, b"new")
    assert [p.name for p in tmp_path.iterdir()] == ["out.png"] and target.read_bytes() == b"new"


def test_a_temporary_whose_writer_is_alive_is_kept(tmp_path):
    import fcntl

    live = tmp_path / ".out.png.0123456789ab.tmp"
    live.write_bytes(b"being written")
    with open(live, "rb") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        atomic.write_bytes(tmp_path / "out.png", b"png")
        assert live.exists()
    atomic.write_bytes(tmp_path / "out.png", b"png")
    assert not live.exists()


def test_only_our_own_temporaries_are_removed(tmp_path):
    for name in (".out.png.tmp", ".out.png.0123456789ab.tmp.bak", ".other.png.0123456789ab.tmp", "out.png.tmp"):
        (tmp_path / name).write_text("not ours")
    os.mkfifo(tmp_path / ".out.png.ffffffffffff.tmp")  # named like ours, but not a file we write: kept
    atomic.write_bytes(tmp_path / "out.png", b"png")
    assert len(list(tmp_path.iterdir())) == 6


# --- Image formats by extension (item 14) -------------------------------------------------------

RGBA = np.dstack([np.full((4, 6), 200, np.uint8), np.full((4, 6), 100, np.uint8), np.zeros((4, 6), np.uint8),
                  np.full((4, 6), 128, np.uint8)])  # fmt: skip


@pytest.mark.parametrize(
    ("name", "pillow_format", "mode"),
    [
        ("a.png", "PNG", "RGBA"),
        ("a", "PNG", "RGBA"),
        ("a.jpg", "JPEG", "RGB"),
        ("a.JPEG", "JPEG", "RGB"),
        ("a.webp", "WEBP", "RGBA"),
    ],
)
def test_an_image_is_written_in_the_format_its_extension_names(tmp_path, name, pillow_format, mode):
    path = atomic.write_image(tmp_path / name, RGBA)
    with Image.open(path) as image:
        assert (image.format, image.mode, image.size) == (pillow_format, mode, (6, 4))
        pixels = np.asarray(image)
    if pillow_format != "JPEG":  # PNG and lossless WebP keep every value
        assert np.array_equal(pixels, RGBA)
    else:  # the alpha is dropped, not composited: the colours stay as rendered
        assert np.abs(pixels.astype(int) - RGBA[..., :3]).max() <= 3


@pytest.mark.parametrize("name", ["a.gif", "a.tiff", "a.png.txt"])
def test_an_extension_we_do_not_write_is_refused_by_name(tmp_path, name):
    with pytest.raises(SceneError, match=rf"'{re.escape(str(tmp_path / name))}': '\.\w+' is not an image format"):
        atomic.write_image(tmp_path / name, RGBA)
    assert not list(tmp_path.iterdir())


# --- Folders swapped in whole (item 10) ---------------------------------------------------------


def _build(files):
    def build(folder):
        for name, text in files.items():
            (folder / name).parent.mkdir(parents=True, exist_ok=True)
            (folder / name).write_text(text)
        return "built"

    return build


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two renames"])
def test_a_folder_is_replaced_whole(tmp_path, monkeypatch, exchange):
    if not exchange:
        monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    out = tmp_path / "gallery"
    assert atomic.replace_folder(out, _build({"index.html": "one", "images/a.png": "a"})) == "built"
    assert atomic.replace_folder(out, _build({"index.html": "two"})) == "built"
    assert sorted(p.name for p in out.iterdir()) == ["index.html"] and (out / "index.html").read_text() == "two"
    assert [p.name for p in tmp_path.iterdir()] == ["gallery"]


def test_a_failed_build_leaves_the_old_folder_and_no_temporary(tmp_path):
    out = tmp_path / "gallery"
    atomic.replace_folder(out, _build({"index.html": "old", "images/a.png": "a"}))

    def half(folder):
        (folder / "index.html").write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic.replace_folder(out, half)
    assert (out / "index.html").read_text() == "old" and (out / "images" / "a.png").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["gallery"]


def test_a_folder_a_killed_build_left_is_removed_by_the_next(tmp_path):
    abandoned = tmp_path / ".gallery.0123456789ab.tmp"
    (abandoned / "images").mkdir(parents=True)
    atomic.replace_folder(tmp_path / "gallery", _build({"index.html": "new"}))
    assert [p.name for p in tmp_path.iterdir()] == ["gallery"]


def test_the_working_folder_is_not_swapped_away(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OSError, match="is the working folder or holds it"):
        atomic.replace_folder(".", _build({"index.html": "new"}))
    assert not list(tmp_path.iterdir())
