"""Judge any RGBA image against the float64 reference: a user's own renderer's, with its own
G-buffer or with one we rasterize (the wgpu backend's) from the scene.

The image is wrapped in :class:`ImageBackend`, a backend of the contract (backends/contract.py)
that "renders" the image and G-buffer it was given, so the cross-check judges it exactly as it
judges our backends: the same tolerances, the same rules, the same attribution of a failure to
a lighting term.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...backends.contract import BackendInfo, Capabilities
from ...errors import RenderError
from ...frame.plan import FramePlan
from ...frame.result import Frame, GBuffer, Timing
from ...scene.model import Scene
from ...verify import metrics
from ...verify.crosscheck import CrossCheckReport, crosscheck
from ...verify.metrics import Tolerance
from .run import findings, images_of

GBUFFER_LENDER = "wgpu"
"""Whose G-buffer judges an image given without one: the wgpu backend's (lavapipe, Mesa's grid)."""


class ImageBackend:
    """A backend of the contract that returns a given image (and G-buffer, if given)."""

    def __init__(
        self,
        name: str,
        image: np.ndarray,
        gbuffer: GBuffer | None = None,
        samples: int = 1,
        info: BackendInfo | None = None,
        subpixel_bits: int = 8,
    ):
        self.name = name
        self.image = metrics.as_uint8(np.asarray(image))
        if self.image.ndim != 3 or self.image.shape[2] != 4:
            raise ValueError(f"{name}: expected an H x W x 4 RGBA image, got shape {self.image.shape}")
        self.gbuffer = gbuffer
        self._info = info or BackendInfo(name, "an image given to assert_lit_like")
        self.capabilities = Capabilities(
            outputs=frozenset({"colour", "gbuffer"} if gbuffer is not None else {"colour"}),
            gbuffer_formats=("rgba32float",) if gbuffer is not None else (),
            triangles=gbuffer is not None and gbuffer.triangle is not None,
            sample_counts=(samples,),
            subpixel_bits=subpixel_bits,
            max_size=max(self.image.shape[:2]),
        )

    def refusal(self, scene: Scene, base_dir: str | Path | None = None) -> None:
        return None

    def info(self) -> BackendInfo:
        return self._info

    def render(self, plan: FramePlan, /) -> Frame:
        height, width = self.image.shape[:2]
        if tuple(plan.size) != (width, height):
            raise RenderError(f"{self.name}: the image is {width}x{height}, the plan {plan.size[0]}x{plan.size[1]}")
        if plan.wants("gbuffer"):
            return Frame(plan, Timing(0.0), gbuffer=self.gbuffer)
        return Frame(plan, Timing(0.0), image=self.image)

    def close(self) -> None:
        pass

    def __enter__(self) -> ImageBackend:
        return self

    def __exit__(self, *exc: object) -> None:
        pass


@dataclass
class ImageVerdict:
    """The judge's verdict on an image: the report, the image's findings (run.findings), its
    images as PNG bytes, and the message a failing assertion prints."""

    report: CrossCheckReport
    name: str
    found: dict[str, Any]
    images: dict[str, bytes] = field(default_factory=dict)
    label: str = ""  # the name the caller gave (``name`` differs where it is also the G-buffer's lender)

    @property
    def passed(self) -> bool:
        return self.found["outcome"] == "pass"

    def message(self) -> str:
        """The verdict, what each rule excused, and the term the attribution names."""
        report, found = self.report, self.found
        run = report.runs[self.name]
        via = "its own G-buffer" if run.gbuffer_source == self.name else f"{run.gbuffer_source}'s G-buffer"
        lines = [
            f"{report.scene} ({report.model}, {report.frequency}, {report.size[0]}x{report.size[1]}, "
            f"{report.msaa} sample(s)) by {self.label or self.name}: {found['outcome'].upper()} against the float64 "
            f"reference on {via}"
        ]
        lines += [f"  {line}" for line in found["failures"] or [found.get("reason", "")] if line]
        excused = ", ".join(f"{rule} {count}" for rule, count in found["excused"].items()) or "no rule applied"
        lines.append(f"  pixels judged: {found['judged']}; excused by rule: {excused}")
        attribution = report.attributions.get(self.name)
        if attribution is not None:
            lines.append(f"  attribution: {attribution.summary()}")
        return "\n".join(lines)


def judge_image(
    image: np.ndarray,
    scene: Scene,
    *,
    name: str = "image",
    samples: int = 1,
    gbuffer: GBuffer | None = None,
    base_dir: str | Path | None = None,
    tolerance: Tolerance | None = None,
    info: BackendInfo | None = None,
) -> ImageVerdict:
    """Judge ``image`` (H x W x 4, uint8 or float in [0, 1]) of ``scene`` against the reference on
    ``gbuffer`` (the user's renderer's) or, without one, on the wgpu backend's G-buffer."""
    label = name
    if gbuffer is None and name == GBUFFER_LENDER:  # its image beside its own G-buffer pass: two runs
        name = f"{name}-image"
    backend = ImageBackend(name, image, gbuffer, samples, info)
    height, width = backend.image.shape[:2]
    names = [name] if gbuffer is not None else [name, GBUFFER_LENDER]
    report = crosscheck(
        scene,
        names,
        (width, height),
        msaa=samples,
        renderers={name: backend},
        base_dir=base_dir,
        reference_tolerance=tolerance if tolerance is not None else Tolerance.reference(),
    )
    return ImageVerdict(report, name, findings(report, name), images_of(report, name), label)
