"""Many lights: FAST_LERP with the light tree, FAST_LERP with the power CDF and Cycles on
one generated scene, at equal noise, measured side by side in one run.

The scene (bpy): a chalk floor (Fast Lerp s = 0) with Fast Lerp spheres (s = 0.5),
``--points`` point lights and ``--areas`` area lights of random power and colour
scattered over 12 x 12 m, an emissive torus of ``--torus`` x 40 quads (10 240
triangles at the default 128) and a dim constant world. Each engine renders the series
``--samples`` (timed from scene to image: FAST_LERP's export, BVH and light-tree build
and render, Cycles' whole ``bpy.ops.render.render``), interleaved so the machine's load
falls alike, after one untimed warm-up each; then the references: FAST_LERP's tree at
``--reference-samples`` (the expectation both kernel variants share), Cycles' as four
seeds. Noise is the relative RMSE against the engine's own reference less the
reference's noise (addon/compare/metrics.py); the equal-noise speed-up is the other
engine's time to reach FAST_LERP's noise at the largest count over FAST_LERP's time
there. Writes bench/results/many_lights.json and prints the table.

    HOME=$(mktemp -d) .venv/bin/python -m bench.many_lights [--size 80] [--samples 8,16,32,64]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import random
import sys
import time

import bpy
import numpy as np

import addon
from addon.compare import cycles, kernel, metrics
from addon.compare.run import parse_samples
from bench import elapsed_log
from bench.scenes import bpy_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

RESULTS = os.path.join(ROOT, "bench", "results")
SERIES_SEED, REFERENCE_SEED, CYCLES_SEEDS = 1, 1000, 4


def build(size: int, points: int, areas: int, torus: int, bounces: int):
    """The many-lights scene in the current file (bpy); returns it."""
    rng = random.Random(12)
    scene = bpy_scene.empty_scene(size, size * 3 // 4)
    scene.render.engine = "FAST_LERP"
    scene.fast_lerp.max_bounces = bounces
    floor = bpy_scene.material("floor", "fast_lerp", (0.7, 0.7, 0.7), 0.0)
    bpy_scene.add_plane("Floor", floor, 30.0)
    for k, (x, y) in enumerate([(-2.5, -1.0), (0.0, 1.5), (2.5, -0.5), (-1.0, 3.5)]):
        mat = bpy_scene.material(f"ball{k}", "fast_lerp", (0.8, 0.5 + 0.1 * k, 0.3), 0.5)
        bpy_scene.add_sphere(f"Ball{k}", mat, (x, y, 0.6), 0.6, 48)
    glow = bpy_scene.material("glow", "emission", (1.0, 0.7, 0.4), 4.0)
    bpy.ops.mesh.primitive_torus_add(major_segments=torus, minor_segments=40, major_radius=1.6,
                                     minor_radius=0.12, location=(0.5, 0.5, 2.2))  # fmt: skip
    ring = bpy.context.active_object
    ring.data.materials.append(glow)
    for k in range(points):
        light = bpy.data.lights.new(f"P{k}", "POINT")
        light.energy = rng.uniform(5.0, 40.0)
        light.shadow_soft_size = 0.05
        light.color = (rng.uniform(0.5, 1), rng.uniform(0.5, 1), rng.uniform(0.5, 1))
        obj = bpy.data.objects.new(f"P{k}", light)
        scene.collection.objects.link(obj)
        obj.location = (rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(0.3, 2.5))
    for k in range(areas):
        x, y = rng.uniform(-6, 6), rng.uniform(-6, 6)
        obj = bpy_scene.add_area_light(f"A{k}", (x, y, rng.uniform(1.0, 3.0)),
                                       (x + rng.uniform(-1, 1), y + rng.uniform(-1, 1), 0.0),
                                       rng.uniform(10.0, 60.0), 0.4)  # fmt: skip
        obj.data.color = (rng.uniform(0.5, 1), rng.uniform(0.5, 1), rng.uniform(0.5, 1))
    bpy_scene.set_world((0.5, 0.6, 0.8), 0.05)
    bpy_scene.add_camera((0.0, -9.0, 6.0), (0.0, 0.5, 0.3), 28.0)
    return scene


def render_kernel(depsgraph, samples: int, seed: int, bounces: int, sampler: str):
    """FAST_LERP from the export on: (image, variance of the mean, seconds)."""
    import fastlerp_kernel

    start = time.perf_counter()
    scene = kernel.exported_scene(depsgraph).scene
    result = fastlerp_kernel.render(scene, samples=samples, max_bounces=bounces, mode="nee",
                                    seed=seed, light_sampler=sampler)  # fmt: skip
    seconds = time.perf_counter() - start
    n = np.maximum(result.count, 1).astype(np.float64)[..., None]
    return result.combined[..., :3].astype(np.float64), result.variance / n, seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", type=int, default=80, help="image width (height 3/4 of it)")
    parser.add_argument("--samples", type=parse_samples, default=(8, 16, 32, 64))
    parser.add_argument("--reference-samples", type=int, default=1024)
    parser.add_argument("--points", type=int, default=80)
    parser.add_argument("--areas", type=int, default=40)
    parser.add_argument("--torus", type=int, default=128, help="major segments of the torus")
    parser.add_argument("--bounces", type=int, default=2)
    args = parser.parse_args(argv)
    start = time.perf_counter()

    log = elapsed_log(start)

    addon.register()
    scene = build(args.size, args.points, args.areas, args.torus, args.bounces)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    exported = kernel.exported_scene(depsgraph).scene
    triangles = sum(len(m.indices) for m in exported.meshes)
    log(f"{len(exported.lights)} lights, {triangles} triangles")

    engines = {"tree": {}, "power": {}, "cycles": {}}
    for data in engines.values():
        data.update(series={}, seconds={})

    def cycles_render(samples, seed):
        with cycles.unbiased_settings(scene, args.bounces):
            image, seconds = cycles.render(scene, samples, seed)
        return image[..., :3].astype(np.float64), seconds

    render_kernel(depsgraph, 1, SERIES_SEED, args.bounces, "tree")  # warm-up
    cycles_render(1, SERIES_SEED)
    for n in args.samples:
        for sampler in ("tree", "power"):
            image, _, seconds = render_kernel(depsgraph, n, SERIES_SEED, args.bounces, sampler)
            engines[sampler]["series"][n], engines[sampler]["seconds"][n] = image, seconds
            log(f"FAST_LERP {sampler} {n} samples: {seconds:.2f} s")
        image, seconds = cycles_render(n, SERIES_SEED)
        engines["cycles"]["series"][n], engines["cycles"]["seconds"][n] = image, seconds
        log(f"Cycles {n} samples: {seconds:.2f} s")
    ref, ref_var, seconds = render_kernel(depsgraph, args.reference_samples, REFERENCE_SEED,
                                          args.bounces, "tree")  # fmt: skip
    log(f"FAST_LERP reference, {args.reference_samples} samples: {seconds:.1f} s")
    for sampler in ("tree", "power"):
        engines[sampler].update(reference=ref, variance=ref_var)
    stack = []
    for k in range(CYCLES_SEEDS):
        image, seconds = cycles_render(args.reference_samples // CYCLES_SEEDS, REFERENCE_SEED + k)
        stack.append(image)
        log(f"Cycles reference, seed {k + 1}/{CYCLES_SEEDS}: {seconds:.1f} s")
    stack = np.stack(stack)
    engines["cycles"].update(reference=stack.mean(axis=0),
                             variance=stack.var(axis=0, ddof=1) / len(stack))  # fmt: skip

    curves = {}
    for name, data in engines.items():
        samples = sorted(data["series"])
        curves[name] = {
            "samples": samples,
            "seconds": [float(data["seconds"][n]) for n in samples],
            "relative_rmse": [metrics.relative_rmse(data["series"][n], data["reference"], None,
                                                    data["variance"]) for n in samples],
        }  # fmt: skip

    def speedup(fast, other):
        s, level, extrapolated = metrics.equal_noise_speedup(
            curves[fast]["seconds"], curves[fast]["relative_rmse"],
            curves[other]["seconds"], curves[other]["relative_rmse"],
        )  # fmt: skip
        return {"speedup": s, "noise": level, "extrapolated": extrapolated}

    result = {
        "machine": f"{platform.node()} ({os.cpu_count()} CPUs, {platform.machine()})",
        "blender": bpy.app.version_string,
        "resolution": [scene.render.resolution_x, scene.render.resolution_y],
        "lights": len(exported.lights),
        "triangles": triangles,
        "max_bounces": args.bounces,
        "reference_samples": args.reference_samples,
        "relative_error_vs_cycles": metrics.relative_error(ref, engines["cycles"]["reference"]),
        "curves": curves,
        "equal_noise": {
            "tree_vs_cycles": speedup("tree", "cycles"),
            "power_vs_cycles": speedup("power", "cycles"),
            "tree_vs_power": speedup("tree", "power"),
        },
        "minutes": (time.perf_counter() - start) / 60,
    }
    os.makedirs(RESULTS, exist_ok=True)
    from addon.compare.report_files import nan_to_none

    with open(os.path.join(RESULTS, "many_lights.json"), "w") as f:
        json.dump(nan_to_none(result), f, indent=1)
    print()
    print("| engine | " + " | ".join(f"{n} spp: s, rel. RMSE" for n in args.samples) + " |")
    print("|---|" + "---|" * len(args.samples))
    for name, label in (("tree", "FAST_LERP, light tree"), ("power", "FAST_LERP, power CDF"),
                        ("cycles", "Cycles")):  # fmt: skip
        c = curves[name]
        cells = [f"{t:.2f}, {e:.3f}" for t, e in zip(c["seconds"], c["relative_rmse"], strict=True)]
        print(f"| {label} | " + " | ".join(cells) + " |")
    print()
    for key, label in (("tree_vs_cycles", "FAST_LERP (tree) over Cycles"),
                       ("power_vs_cycles", "FAST_LERP (power CDF) over Cycles"),
                       ("tree_vs_power", "light tree over power CDF")):  # fmt: skip
        e = result["equal_noise"][key]
        mark = " (extrapolated)" if e["extrapolated"] else ""
        print(f"equal-noise speed-up, {label}: {e['speedup']:.2f}x at relative RMSE "
              f"{e['noise']:.3f}{mark}")  # fmt: skip
    for other in ("power", "cycles"):
        ratio = (curves[other]["relative_rmse"][-1] / curves["tree"]["relative_rmse"][-1]) ** 2
        print(
            f"noise variance of {other} over the tree's at {args.samples[-1]} samples: {ratio:.2f}x"
        )
    print(f"\n{result['lights']} lights, {triangles} triangles, "
          f"{result['resolution'][0]}x{result['resolution'][1]}, {args.bounces} bounces; "
          f"FAST_LERP vs Cycles reference relative error {result['relative_error_vs_cycles']:.3f}; "
          f"{result['machine']}; {result['minutes']:.1f} min")  # fmt: skip
    return 0 if all(math.isfinite(e["speedup"]) for e in result["equal_noise"].values()) else 1


if __name__ == "__main__":
    sys.exit(main())
