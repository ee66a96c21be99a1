"""FAST_LERP against Cycles on a textured asset imported from glTF and from USD.

The asset (bench/scenes/asset_scene.py) is built in code, written with Blender's glTF and
USD exporters, imported into a fresh file as a user would and staged with an HDRI world, an
area light and a camera. Both engines render it with the fair reference settings (no
adaptive sampling, denoising, clamping or light threshold, blur_glossy 0, equal bounces, a
one-pixel box filter). Per material region (the pixels each material covers,
addon/compare/kernel.coverage) and overall it prints:

- the paper's relative error sum|FAST_LERP - Cycles| / sum|Cycles| beside its noise floor
  (what two noisy renders of one image differ by, bench/calibrate.measure): an error at
  the floor is noise;
- the bias (sum FAST_LERP - sum Cycles) / sum Cycles with its standard error.

Variants take away from the file both engines render, one after the other, the parts of
Principled that FAST_LERP lacked before the Principled layers landed, so that each drop of
the error was that cause's share (README gives those figures); now each must agree too: "as
imported"; "no specular layer" (Specular IOR Level 0); "+ single-scatter GGX"; "+ white
metal" (the metallic Fresnel is 1 at every angle for a white metal).

    HOME=$(mktemp -d) .venv/bin/python -m bench.asset [--width 80] [--height 60]
        [--samples 1024] [--cycles-samples 1024] [--variants all|imported] [--write]

--write stores bench/results/asset.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import tempfile
import time

import bpy
import numpy as np

import addon
from addon.compare import cycles, kernel
from bench import calibrate, elapsed_log
from bench.scenes import asset_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS_PATH = os.path.join(ROOT, "bench", "results", "asset.json")
BOUNCES = 4
VARIANTS = ("as imported", "no specular layer", "+ single-scatter GGX", "+ white metal")


def _principled_nodes():
    for mat in bpy.data.materials:
        for node in mat.node_tree.nodes if mat.node_tree else ():
            if node.bl_idname == "ShaderNodeBsdfPrincipled":
                yield mat, node


def strip(variant: str) -> None:
    """Take away from the staged asset what ``variant`` names (and the variants before it)."""
    level = VARIANTS.index(variant)
    for mat, node in _principled_nodes():
        if level >= 1:
            node.inputs["Specular IOR Level"].default_value = 0.0
        if level >= 2:
            node.distribution = "GGX"
        if level >= 3 and mat.name == "Brass":
            for link in list(node.inputs["Base Color"].links):
                mat.node_tree.links.remove(link)
            node.inputs["Base Color"].default_value = (1.0, 1.0, 1.0, 1.0)


def bias(fast_lerp, variance, a, b, mask) -> tuple[float, float]:
    """(sum FAST_LERP - sum Cycles) / sum Cycles over the mask, and its standard error from
    the FAST_LERP variance of the mean and the two Cycles renders' difference."""
    w = mask[..., None]
    cycles_mean = 0.5 * (a + b)
    total = float(np.sum(w * cycles_mean))
    diff = float(np.sum(w * (fast_lerp - cycles_mean))) / total
    cycles_var = float(np.sum(w * (a - b))) ** 2 / 4.0  # of the mean of a and b, one number
    kernel_var = float(np.sum(w * w * variance))
    return diff, math.sqrt(cycles_var + kernel_var) / total


def measure(path: str, variant: str, args, log) -> dict:
    scene = asset_scene.import_asset(path)
    asset_scene.stage(scene, args.width, args.height)
    strip(variant)
    exported = kernel.exported_scene(bpy.context.evaluated_depsgraph_get())
    masks = kernel.coverage(exported.scene)
    start = time.perf_counter()
    fast_lerp, variance, _ = kernel.render(exported.scene, args.samples, seed=11,
                                           max_bounces=BOUNCES, mode="nee")  # fmt: skip
    fast_seconds = time.perf_counter() - start
    half = max(1, args.cycles_samples // 2)
    start = time.perf_counter()
    with cycles.unbiased_settings(scene, BOUNCES):
        a, _ = cycles.render(scene, half, 21)
        b, _ = cycles.render(scene, half, 22)
    cycles_seconds = time.perf_counter() - start
    a, b = a[..., :3].astype(np.float64), b[..., :3].astype(np.float64)
    regions = {m["name"]: masks[..., i] for i, m in enumerate(exported.scene.materials)}
    regions["whole image"] = np.ones(fast_lerp.shape[:2])
    out = {"warnings": exported.warnings, "fast_lerp_seconds": fast_seconds,
           "cycles_seconds": cycles_seconds, "regions": {}}  # fmt: skip
    for name, mask in regions.items():
        error, floor = calibrate.measure(fast_lerp, variance, a, b, mask)
        mean_diff, se = bias(fast_lerp, variance, a, b, mask)
        out["regions"][name] = {"relative_error": error, "noise_floor": floor, "bias": mean_diff,
                                "bias_se": se, "pixels": float(mask.sum())}  # fmt: skip
        log(f"  {name:>12}: error {error:6.2%} (floor {floor:5.2%}), "
            f"bias {mean_diff:+6.2%} +- {se:.2%}")  # fmt: skip
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--width", type=int, default=80)
    parser.add_argument("--height", type=int, default=60)
    parser.add_argument("--samples", type=int, default=1024, help="FAST_LERP samples per pixel")
    parser.add_argument("--cycles-samples", type=int, default=1024,
                        help="Cycles samples (two renders of half each)")  # fmt: skip
    parser.add_argument("--variants", choices=("all", "imported"), default="all")
    parser.add_argument("--write", action="store_true", help="store bench/results/asset.json")
    args = parser.parse_args(argv)
    start = time.perf_counter()

    log = elapsed_log(start)

    addon.register()
    variants = VARIANTS if args.variants == "all" else VARIANTS[:1]
    results = {}
    with tempfile.TemporaryDirectory(prefix="fast-lerp-asset-") as folder:
        paths = asset_scene.export_asset(folder)
        for fmt in asset_scene.FORMATS:
            for variant in variants:
                log(f"{fmt}, {variant}:")
                results[f"{fmt}: {variant}"] = measure(paths[fmt], variant, args, log)
    print(f"\n{'format: variant':>34} {'region':>12} {'error':>7} {'floor':>6} {'bias':>14}")
    for key, r in results.items():
        for name, m in r["regions"].items():
            print(f"{key:>34} {name:>12} {m['relative_error']:7.2%} {m['noise_floor']:6.2%} "
                  f"{m['bias']:+7.2%} +-{m['bias_se']:5.2%}")  # fmt: skip
    elapsed = time.perf_counter() - start
    machine = f"{platform.machine()}, {os.cpu_count()} cores"
    print(f"\n{elapsed / 60:.1f} min on {machine}, Blender {bpy.app.version_string}")
    if args.write:
        result = {"width": args.width, "height": args.height, "fast_lerp_samples": args.samples,
                  "cycles_samples": args.cycles_samples, "bounces": BOUNCES, "machine": machine,
                  "minutes": elapsed / 60, "results": results}  # fmt: skip
        with open(RESULTS_PATH, "w") as f:
            json.dump(result, f, indent=1)
        print(f"wrote {RESULTS_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
