"""A third party's backend that meets the contract with the Protocol alone: ``delegating-wgpu``
draws every plan with a wgpu Renderer it owns and hands the frames back as its own, under its
own name, capabilities and info. It does not subclass PlanRenderer: the Backend Protocol
(wgpu_lighting/backends/contract.py) is the whole contract, and this module plus the entry-point
line beside it (delegating_backend-0.1.dist-info/entry_points.txt) is all a new backend needs
for ``wgpu-lighting backends`` to list it and the conformance suite to pass it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from wgpu_lighting.backends.contract import BackendInfo, Capabilities
from wgpu_lighting.backends.wgpu import Renderer
from wgpu_lighting.errors import SceneError
from wgpu_lighting.frame.plan import FramePlan
from wgpu_lighting.frame.result import Frame
from wgpu_lighting.scene.model import Scene

VERSION = "0.1"


class DelegatingWgpu:
    """The ``delegating-wgpu`` backend. ``overrides`` (WGSL module name -> text, for the
    conformance suite's planted bugs) go to the Renderer it draws with."""

    name = "delegating-wgpu"

    def __init__(self, *, overrides: Mapping[str, str] | None = None):
        self._inner = Renderer(name=self.name, overrides=overrides)
        self.capabilities: Capabilities = self._inner.capabilities

    def refusal(self, scene: Scene, base_dir: str | Path | None = None) -> SceneError | None:
        return self._inner.refusal(scene, base_dir)

    def info(self) -> BackendInfo:
        inner = self._inner.info()
        versions = {**inner.versions, "delegating-backend": VERSION}
        return BackendInfo(self.name, adapter=inner.adapter, driver=inner.driver, versions=versions)

    def render(self, plan: FramePlan, /) -> Frame:
        return self._inner.render(plan)

    def close(self) -> None:
        self._inner.close()

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
