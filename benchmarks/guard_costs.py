"""What each guard and loop of the per-pixel shader costs (issue 13): the peers scene (a seamed
16k-triangle UV sphere given as a Mesh, one directional + one point + one spot light, per-pixel
Blinn-Phong, 512x512, read back) through the Renderer, with named WGSL functions swapped for
their unguarded twins. The swapped images are not checked here (the unguarded twins fail hard
cases on purpose); what is measured is the render pass's GPU time (timestamps) and the wall time
of a frame, medians over alternating rounds in one process, so load on the machine falls on
every variant alike.

    .venv/bin/python benchmarks/guard_costs.py [--rounds 7] [--frames 15]
"""

from __future__ import annotations

import argparse
import re
import statistics
import time

from wgpu_lighting.apps.bench.peers import peers_scene, user_uv_sphere
from wgpu_lighting.backends.wgpu.renderer import Renderer
from wgpu_lighting.shaders.variants import ShaderKey

PLAIN_NORMALIZE = """fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    return normalize(v);
}"""
PLAIN_POW = """fn safe_pow(base: f32, exponent: f32) -> f32 {
    return pow(base, exponent);
}"""
PLAIN_TOWARDS = """fn towards_light(position_view: vec3<f32>, s: Surface) -> TowardsLight {
    let to_light = position_view - s.p_view;
    return TowardsLight(normalize(to_light), length(to_light));
}"""
PLAIN_ATTENUATION = """fn attenuation(distance: f32, k: vec3<f32>) -> f32 {
    return 1.0 / (k.x + k.y * distance + k.z * distance * distance);
}"""
SWAPS = {
    "normalize_or_zero -> normalize": [("normalize_or_zero", PLAIN_NORMALIZE)],
    "safe_pow -> pow": [("safe_pow", PLAIN_POW)],
    "towards_light without d = 0 select": [("towards_light", PLAIN_TOWARDS)],
    "attenuation without max": [("attenuation", PLAIN_ATTENUATION)],
}
SWAPS["all guards plain"] = [swap for swaps in SWAPS.values() for swap in swaps]


def replace_function(source: str, name: str, text: str) -> str:
    """``source`` with the WGSL function ``name`` (up to its closing brace at column 0) replaced."""
    match = re.search(rf"^fn {name}\(.*?^\}}", source, re.S | re.M)
    if match is None:
        raise KeyError(name)
    return source[: match.start()] + text + source[match.end() :]


def constant_loop_bounds(source: str) -> str:
    """The three light loops with literal bounds (this scene: one light of each kind): the
    shipped variant's override constants (variants.LIGHT_LAYOUT) should cost the same."""
    for kind, (lo, hi) in {"directional": (0, 1), "point": (1, 2), "spot": (2, 3)}.items():
        source = re.sub(
            rf"(fn sum_{kind}_lights.*?for \(var i = )[^;]+;( i < )[^;]+;",
            rf"\g<1>{lo}u;\g<2>{hi}u;",
            source,
            count=1,
            flags=re.S,
        )
    return source


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--frames", type=int, default=15)
    parser.add_argument("--triangles", choices=["16k", "250k"], default="16k")
    args = parser.parse_args()
    rows, cols = (64, 128) if args.triangles == "16k" else (250, 500)
    scene = peers_scene(user_uv_sphere(rows, cols))
    renderer = Renderer()
    key = ShaderKey.for_scene(scene)
    base = key.source()
    sources = {"as shipped": base}
    for label, swaps in SWAPS.items():
        text = base
        for name, plain in swaps:
            text = replace_function(text, name, plain)
        sources[label] = text
    sources["constant loop bounds"] = constant_loop_bounds(base)
    sources["all guards plain + constant bounds"] = constant_loop_bounds(sources["all guards plain"])
    modules = {label: renderer.device.create_shader_module(label=label, code=text) for label, text in sources.items()}
    gpu: dict[str, list[float]] = {label: [] for label in sources}
    wall: dict[str, list[float]] = {label: [] for label in sources}
    for round_index in range(args.rounds + 1):
        for label, module in modules.items():
            renderer._modules[key] = module  # benchmark only: the variant's module swapped
            renderer._pipelines.clear()
            renderer.render(scene, (512, 512))
            for _ in range(args.frames):
                renderer.render(scene, (512, 512))
                if round_index:  # round 0 warms up
                    timing = renderer.last_timing
                    wall[label].append(timing.wall_ms)
                    gpu[label].append(timing.gpu_ms or float("nan"))
    print(
        f"{args.triangles} seamed sphere, 3 lights, per_pixel blinn_phong, 512x512, cull auto; "
        f"medians of {args.rounds} alternating rounds x {args.frames} frames; {time.strftime('%Y-%m-%d %H:%M')}"
    )
    reference = statistics.median(gpu["as shipped"])
    print(f"{'variant':40s} {'GPU ms':>8s} {'wall ms':>8s} {'GPU vs shipped':>15s}")
    for label in sources:
        g, w = statistics.median(gpu[label]), statistics.median(wall[label])
        print(f"{label:40s} {g:8.2f} {w:8.2f} {g / reference:14.2f}x")


if __name__ == "__main__":
    main()
