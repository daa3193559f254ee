"""Choosing a wgpu adapter and opening a device on it.

The default is Mesa's lavapipe (software Vulkan), the GPU every machine of this project has,
so images are reproducible. ``WGPU_LIGHTING_ADAPTER`` or the ``adapter`` argument choose
another: ``vulkan`` (the default), ``gl`` / ``opengl`` (wgpu's OpenGL backend on the same Mesa),
or any substring of an adapter's description (``llvmpipe``, ``NVIDIA``...).
"""

from __future__ import annotations

import importlib
import os
import sys
import threading
from dataclasses import dataclass
from functools import cache

# Mesa's device-select layer prints "XDG_RUNTIME_DIR is invalid" on headless machines unless
# told to stay out of the way; it must be set before the first adapter request (docs/spec.md s. 7).
os.environ.setdefault("NODEVICE_SELECT", "1")

import wgpu

from ...errors import BackendUnavailable
from . import precompiled_ffi

ADAPTER_ENV = "WGPU_LIGHTING_ADAPTER"
OPTIONAL_FEATURES = ("timestamp-query", "shader-f16", "float32-filterable")
_BACKEND_ALIASES = {"vulkan": "Vulkan", "gl": "OpenGL", "opengl": "OpenGL", "metal": "Metal", "d3d12": "D3D12"}


# --- start-up: wgpu-py's C type strings, parsed once -------------------------------------------
#
# wgpu-py talks to wgpu-native through cffi in ABI mode. The first time it uses a C type string
# ("WGPUDeviceDescriptor *", ...) cffi parses it with pycparser, and each parse re-reads a
# "typedef int X;" line for every typedef of wgpu's header (thousands): 10-15 ms a string on
# this machine. A renderer's first frame meets about 70 such strings, so that parsing was about
# 1 s of the 1.2 s from adapter to first image. preparse_ffi_types() parses them all in ONE
# pycparser call and stores the results where cffi would have (same parser, same types: only
# the number of passes changes). The list below is what the renderer, the G-buffer, the vertex
# check and gpu_normals use on wgpu-py 0.32; a string not listed is parsed on first use as
# before, and any change in cffi's internals makes this a no-op, never an error.
FFI_TYPES = (
    "void(WGPULogLevel, WGPUStringView, void *)",
    "WGPUStringView *",
    "WGPUInstanceDescriptor *",
    "WGPUAdapter[]",
    "WGPUAdapterInfo *",
    "WGPUChainedStruct *",
    "WGPUNativeLimits *",
    "WGPULimits *",
    "char []",
    "WGPUQueueDescriptor *",
    "WGPUDeviceExtras *",
    "WGPUChainedStruct * ",
    "void(WGPUDevice const *, WGPUDeviceLostReason, WGPUStringView, void *, void *)",
    "WGPUDeviceLostCallbackInfo *",
    "void(WGPUDevice const *, WGPUErrorType, WGPUStringView, void *, void *)",
    "WGPUUncapturedErrorCallbackInfo *",
    "WGPUFeatureName[]",
    "WGPUDeviceDescriptor *",
    "void(WGPURequestDeviceStatus, WGPUDevice, WGPUStringView, void *, void *)",
    "WGPURequestDeviceCallbackInfo *",
    "WGPUBufferBindingLayout *",
    "WGPUBindGroupLayoutEntry *",
    "WGPUBindGroupLayoutEntry[]",
    "WGPUBindGroupLayoutDescriptor *",
    "WGPUBindGroupLayout[]",
    "WGPUPipelineLayoutDescriptor *",
    "WGPUBufferDescriptor *",
    "WGPUBindGroupEntry *",
    "WGPUBindGroupEntry[]",
    "WGPUBindGroupDescriptor *",
    "WGPUQuerySetDescriptor *",
    "intptr_t",
    "WGPUShaderSourceWGSL *",
    "WGPUShaderModuleDescriptor *",
    "WGPUComputeState *",
    "WGPUComputePipelineDescriptor *",
    "WGPUCommandEncoderDescriptor *",
    "WGPUComputePassDescriptor *",
    "uint32_t []",
    "WGPUCommandBufferDescriptor *",
    "WGPUCommandBuffer[]",
    "void(WGPUMapAsyncStatus, WGPUStringView, void *, void *)",
    "WGPUBufferMapCallbackInfo *",
    "WGPUVertexAttribute *",
    "WGPUVertexAttribute[]",
    "WGPUVertexBufferLayout *",
    "WGPUVertexBufferLayout[]",
    "WGPUVertexState *",
    "WGPUPrimitiveStateExtras *",
    "WGPUPrimitiveState *",
    "WGPUStencilFaceState *",
    "WGPUDepthStencilState *",
    "WGPUMultisampleState *",
    "WGPUColorTargetState *",
    "WGPUColorTargetState[]",
    "WGPUFragmentState *",
    "WGPURenderPipelineDescriptor *",
    "WGPUExtent3D *",
    "WGPUTextureDescriptor *",
    "WGPUTextureViewDescriptor *",
    "uint8_t []",
    "uintptr_t",
    "uint8_t *",
    "WGPUPassTimestampWrites *",
    "WGPUColor *",
    "WGPURenderPassColorAttachment *",
    "WGPURenderPassColorAttachment[]",
    "WGPURenderPassDepthStencilAttachment *",
    "WGPURenderPassDescriptor *",
    "WGPUOrigin3D *",
    "WGPUTexelCopyTextureInfo *",
    "WGPUTexelCopyBufferLayout *",
    "WGPUTexelCopyBufferInfo *",
)


def preparse_ffi_types(types=FFI_TYPES) -> int:
    """Parse ``types`` (C type strings) into wgpu-native's cffi type cache in one pass; returns
    how many were new. Disabled by WGPU_LIGHTING_NO_PREPARSE=1 (to measure what it saves)."""
    if os.environ.get("WGPU_LIGHTING_NO_PREPARSE"):
        return 0
    try:
        from wgpu.backends.wgpu_native._ffi import ffi

        missing = [t for t in dict.fromkeys(types) if t not in ffi._parsed_types]
        if not missing:
            return 0
        with ffi._lock:
            # What cffi's parse_type does for one string (cparser.parse_type_and_quals and
            # api._typeof_locked), for all of them as the parameters of one declaration.
            declared_params = ",\n".join(missing)
            ast = ffi._parser._parse(f"void __dummy(\n{declared_params}\n);")[0]
            params = ast.ext[-1].type.args.params
            if len(params) != len(missing):
                return 0
            parsed = {}
            for cdecl, param in zip(missing, params, strict=True):
                ctype, _quals = ffi._parser._get_type_and_quals(param.type)
                raw_function = ctype.is_raw_function
                if raw_function:
                    ctype = ctype.as_function_pointer()
                parsed[cdecl] = (ffi._get_cached_btype(ctype), raw_function)
            ffi._parsed_types.update(parsed)
        return len(parsed)
    except Exception:  # cffi internals differ: keep cffi's own one-at-a-time parsing
        return 0


@dataclass(frozen=True)
class Gpu:
    """An open device and what it is: the adapter's description and the optional features it has."""

    adapter: wgpu.GPUAdapter
    device: wgpu.GPUDevice
    description: str
    backend: str
    features: frozenset[str]

    @property
    def has_timestamps(self) -> bool:
        return "timestamp-query" in self.features


def describe(adapter: wgpu.GPUAdapter) -> str:
    info = adapter.info
    return f"{info['device']} ({info['adapter_type']}) via {info['backend_type']}"


HOST_MATRICES_MODULE = "pyglm.glm"
"""What the first frame's uniforms are made with (shading/host.py): PyGLM, whose import is about
9 ms of Python, imported on a thread while this one waits on wgpu-native (cffi releases the GIL
around its calls) enumerating the adapters and opening the device."""


def _import_on_a_thread(module: str) -> None:
    if module not in sys.modules:
        threading.Thread(target=_import_quietly, args=(module,), name=f"import {module}", daemon=True).start()


def _import_quietly(module: str) -> None:
    try:
        importlib.import_module(module)
    except ImportError:  # the first frame's own import then says what is missing
        pass


def choose_adapter(preference: str | None = None) -> wgpu.GPUAdapter:
    """The adapter ``preference`` names (see the module docstring); Vulkan when it names none."""
    wanted = (preference or os.environ.get(ADAPTER_ENV) or "vulkan").strip()
    _import_on_a_thread(HOST_MATRICES_MODULE)
    precompiled_ffi.install()
    preparse_ffi_types()  # wgpu-py's own parser's cache, when the precompiled declarations are not in use
    adapters = wgpu.gpu.enumerate_adapters_sync()
    backend = _BACKEND_ALIASES.get(wanted.lower())
    if backend is not None:
        matches = [a for a in adapters if a.info["backend_type"] == backend]
    else:
        matches = [a for a in adapters if wanted.lower() in describe(a).lower()]
    if matches:
        return matches[0]
    found = ", ".join(describe(a) for a in adapters) or "none"
    if backend == "Vulkan":
        hint = "install Mesa's lavapipe software Vulkan driver: apt-get install mesa-vulkan-drivers"
    elif backend == "OpenGL":
        hint = "install Mesa's EGL and GL drivers: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"
    else:
        hint = f"set {ADAPTER_ENV} to vulkan, gl or a part of one of the adapters found"
    raise BackendUnavailable(f"no wgpu adapter matches {wanted!r} (found: {found}); {hint}")


@cache
def open_gpu(preference: str | None = None) -> Gpu:
    """One device per adapter preference for the whole process: devices are costly to open
    (most of wgpu's start-up) and every Renderer on the same adapter can share one."""
    adapter = choose_adapter(preference)
    features = [f for f in OPTIONAL_FEATURES if f in adapter.features]
    device = adapter.request_device_sync(required_features=features, label="wgpu-lighting device")
    info = adapter.info
    return Gpu(adapter, device, describe(adapter), info["backend_type"], frozenset(features))
