"""What this machine offers the project: Python, the package versions, the wgpu adapters and the
OpenGL context moderngl gets, with the install command for whatever is missing.

:func:`gather` returns plain data (JSON-ready); ``wgpu-lighting info`` prints it. Nothing here
raises for a missing backend: a failure is recorded as ``error`` with a ``hint``.
"""

from __future__ import annotations

import os
import platform
import sys
from importlib import metadata
from typing import Any

from .. import __version__
from ..extras import pip_command

PACKAGES = {
    "wgpu": None,
    "numpy": None,
    "PyGLM": None,
    "trimesh": None,
    "charset-normalizer": None,
    "Pillow": None,
    "tomli-w": None,
    "moderngl": "gl",
    "PyOpenGL": "fixed-function",
    "playwright": "browser",
    "Pygments": "gallery",
    "matplotlib": "gallery",
    "tqdm": "gallery",
    "flip-evaluator": "flip",
}
"""Distribution names, as pip knows them, and the extra that brings each (None: the core)."""

VULKAN_HINT = "install Mesa's lavapipe software Vulkan driver: apt-get install mesa-vulkan-drivers"
EGL_HINT = "install Mesa's EGL and OpenGL drivers: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"


def gather() -> dict[str, Any]:
    """Everything ``info`` reports, as a dict of plain values."""
    report: dict[str, Any] = {
        "wgpu_lighting": __version__,
        "python": {
            "version": platform.python_version(),
            "implementation": platform.python_implementation(),
            "executable": sys.executable,
            "platform": platform.platform(),
        },
        "packages": package_versions(),
        "wgpu": wgpu_adapters(),
        "opengl": opengl_context(),
    }
    report["hints"] = [h for h in (report["wgpu"].get("hint"), report["opengl"].get("hint")) if h]
    missing = [name for name, version in report["packages"].items() if version is None]
    report["hints"] += [pip_command(extra) if (extra := PACKAGES[name]) else f"pip install {name}" for name in missing]
    report["hints"] = list(dict.fromkeys(report["hints"]))  # an extra bringing several packages: once
    return report


def package_versions() -> dict[str, str | None]:
    """The installed version of each package the project needs; None when it is missing."""
    versions: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def wgpu_adapters() -> dict[str, Any]:
    """The adapters wgpu enumerates, each with its backend (Vulkan, OpenGL, ...) and type (CPU, ...)."""
    # Mesa's device-select layer prints "XDG_RUNTIME_DIR is invalid" unless this is set before
    # the first adapter request (docs/spec.md section 7).
    os.environ.setdefault("NODEVICE_SELECT", "1")
    try:
        import wgpu

        adapters = wgpu.gpu.enumerate_adapters_sync()
    except Exception as error:  # a missing or broken wgpu-native is a finding, not a crash
        return {"adapters": [], "error": f"{type(error).__name__}: {error}", "hint": "pip install 'wgpu>=0.32,<0.33'"}
    found = []
    for adapter in adapters:
        info = adapter.info
        found.append(
            {
                "summary": adapter.summary,
                "device": info.get("device", ""),
                "description": info.get("description", ""),
                "vendor": info.get("vendor", ""),
                "backend_type": info.get("backend_type", ""),
                "adapter_type": info.get("adapter_type", ""),
            }
        )
    result: dict[str, Any] = {"adapters": found, "error": None, "hint": None}
    if not any(a["backend_type"] == "Vulkan" for a in found):
        result["error"] = "no Vulkan adapter"
        result["hint"] = VULKAN_HINT
    return result


def opengl_context() -> dict[str, Any]:
    """GL_RENDERER, GL_VERSION and GL_VENDOR of a headless moderngl context (EGL, GL 3.3 core)."""
    try:
        import moderngl
    except ImportError as error:
        hint = "pip install 'wgpu-lighting[gl]'"
        return {"renderer": None, "version": None, "vendor": None, "error": str(error), "hint": hint}
    try:
        # moderngl-stubs types **settings as dict[str, Any]; moderngl passes them on as keywords.
        ctx = moderngl.create_standalone_context(backend="egl", require=330)  # type: ignore[arg-type]
    except Exception as error:
        return {
            "renderer": None,
            "version": None,
            "vendor": None,
            "error": f"{type(error).__name__}: {error}",
            "hint": EGL_HINT,
        }
    try:
        info = ctx.info
        return {
            "renderer": info["GL_RENDERER"],
            "version": info["GL_VERSION"],
            "vendor": info["GL_VENDOR"],
            "error": None,
            "hint": None,
        }
    finally:
        ctx.release()


def format_report(report: dict[str, Any]) -> str:
    """The report as the lines ``wgpu-lighting info`` prints."""
    py = report["python"]
    lines = [
        f"wgpu-lighting {report['wgpu_lighting']}",
        f"Python {py['version']} ({py['implementation']}) on {py['platform']}",
        "",
        "Packages:",
    ]
    width = max(map(len, report["packages"]))
    for name, version in report["packages"].items():
        lines.append(f"  {name:<{width}}  {version or 'MISSING'}")
    lines += ["", "wgpu adapters:"]
    lines += [f"  {a['summary']}" for a in report["wgpu"]["adapters"]] or ["  none"]
    if report["wgpu"]["error"]:
        lines.append(f"  problem: {report['wgpu']['error']}")
    gl = report["opengl"]
    lines += ["", "OpenGL (moderngl, EGL):"]
    if gl["error"]:
        lines.append(f"  problem: {gl['error']}")
    else:
        lines += [
            f"  GL_RENDERER  {gl['renderer']}",
            f"  GL_VERSION   {gl['version']}",
            f"  GL_VENDOR    {gl['vendor']}",
        ]
    if report["hints"]:
        lines += ["", "To fix:"] + [f"  {hint}" for hint in report["hints"]]
    return "\n".join(lines)
