"""Time to a clean image on the standard scene: adaptive sampling and the Quality presets.

    HOME=$(mktemp -d) .venv/bin/python -m bench.clean_image [--size 96] [--material plastic] [--reference-samples 2048]

1. Time to a noise level with adaptive sampling off and on, in FAST_LERP and in Cycles,
   side by side in one run: each engine renders a series at fixed sample counts (off) and
   at noise thresholds (on); the noise is the relative RMSE against the engine's own
   converged render (its estimator's noise, not the two engines' difference) and the time
   at the target noise is read off each trade curve (compare.metrics.time_at_noise).
   Both engines render the unbiased estimator otherwise (compare/cycles.py's settings).
2. The Quality presets (addon/properties.PRESETS) through the FAST_LERP engine, denoising
   included: wall seconds and the error of the Combined against Cycles' converged
   reference of the same scene at Cycles' factory bounce limits with clamping off.

Prints the tables and writes bench/results/clean_image.json. Seconds are wall times of
whole renders (scene sync or export, BVH, sampling, denoising).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import bpy
import numpy as np

import addon
from addon import export, properties, session
from addon.compare import cycles, metrics
from addon.compare.report_files import nan_to_none
from addon.compare.run import _machine
from bench import elapsed_log
from bench.scenes import standard_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BOUNCES = 4
FIXED_SAMPLES = (16, 32, 64, 128, 256, 512)
THRESHOLDS = (0.2, 0.1, 0.05, 0.02, 0.01)
ADAPTIVE_MAX_SAMPLES = 1024
REFERENCE_BOUNCES = 12  # Cycles' factory Max Bounces


def fast_lerp(scene, samples: int, threshold: float = 0.0, seed: int = 1, bounces=BOUNCES):
    """The kernel on the exported scene (as the engine renders it): (RGB, seconds, mean spp)."""
    import fastlerp_kernel

    exported = export.export_scene(bpy.context.evaluated_depsgraph_get())
    start = time.perf_counter()
    result = fastlerp_kernel.render(exported.scene, samples=samples, max_bounces=bounces,
                                    seed=seed, adaptive_threshold=threshold)  # fmt: skip
    seconds = time.perf_counter() - start
    return result.combined[..., :3].astype(np.float64), seconds, float(result.count.mean())


def cycles_render(scene, samples: int, threshold: float = 0.0, bounces: int = BOUNCES, seed=1):
    """Cycles with the reference settings, adaptive sampling at ``threshold`` (0: off)."""
    with cycles.unbiased_settings(scene, bounces):
        scene.cycles.use_adaptive_sampling = threshold > 0
        scene.cycles.adaptive_threshold = threshold
        scene.cycles.adaptive_min_samples = 0
        image, seconds = cycles.render(scene, samples, seed)
    return image[..., :3].astype(np.float64), seconds


def pixel_error(image, reference) -> float:
    """The mean over pixels of the error adaptive sampling bounds, measured against the
    converged reference R: |I - R|_1 / (1e-4 + sqrt(S)), S = R's r + g + b (S once S >= 1)."""
    s = reference.sum(axis=2)
    norm = np.where(s < 1.0, np.sqrt(np.maximum(s, 0.0)), s)
    return float(np.mean(np.abs(image - reference).sum(axis=2) / (1e-4 + norm)))


MEASURES = {"relative_rmse": metrics.relative_rmse, "pixel_error": pixel_error}


def series(render, reference):
    """Seconds and both noise measures of fixed-count and adaptive renders."""
    out = {"off": {"seconds": [], "samples": [], **{m: [] for m in MEASURES}},
           "on": {"seconds": [], "samples": [], "threshold": [], **{m: [] for m in MEASURES}}}  # fmt: skip
    for key, runs in (("off", [(n, 0.0) for n in FIXED_SAMPLES]),
                      ("on", [(ADAPTIVE_MAX_SAMPLES, t) for t in THRESHOLDS])):  # fmt: skip
        for n, t in runs:
            image, seconds, spp = render(n, t)
            out[key]["seconds"].append(seconds)
            out[key]["samples"].append(spp)
            for name, measure in MEASURES.items():
                out[key][name].append(measure(image, reference))
            if key == "on":
                out[key]["threshold"].append(t)
    return out


def time_to_noise(curves: dict, measure: str, target: float) -> dict:
    off, off_x = metrics.time_at_noise(curves["off"]["seconds"], curves["off"][measure], target)
    on, on_x = metrics.time_at_noise(curves["on"]["seconds"], curves["on"][measure], target)
    return {"off": off, "on": on, "speedup": off / on, "extrapolated": off_x or on_x}


def presets(scene, reference, own) -> list[dict]:
    """Each preset through the engine; errors against Cycles' converged ``reference`` and
    FAST_LERP's own converged render ``own`` (same bounces and no clamping)."""
    rows = []
    props = scene.fast_lerp
    props.sample_clamp_indirect = 10.0  # Cycles' factory clamp, as a user renders
    for name in properties.PRESETS:
        scene.render.engine = "FAST_LERP"
        props.quality = name
        props.seed = 1
        start = time.perf_counter()
        bpy.ops.render.render()
        seconds = time.perf_counter() - start
        record = session.LAST_RENDER
        if record.error:
            raise RuntimeError(record.error)
        final = record.denoised if record.denoised is not None else record.result.combined
        noisy = record.result.combined
        rows.append({
            "preset": name.title(), **properties.PRESETS[name], "seconds": seconds,
            "denoise_seconds": record.denoise_seconds,
            "mean_samples": float(record.result.count.mean()),
            "relative_rmse": metrics.relative_rmse(final[..., :3], reference),
            "relative_error": metrics.relative_error(final[..., :3], reference),
            "noisy_relative_rmse": metrics.relative_rmse(noisy[..., :3], reference),
            "own_relative_rmse": metrics.relative_rmse(final[..., :3], own),
            "own_noisy_relative_rmse": metrics.relative_rmse(noisy[..., :3], own),
            "warnings": list(record.warnings),
        })  # fmt: skip
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", type=int, default=96)
    parser.add_argument("--material", default="plastic", choices=sorted(standard_scene.MATERIALS))
    parser.add_argument("--reference-samples", type=int, default=2048)
    parser.add_argument("--target", type=float, default=0.05, help="relative RMSE to reach")
    parser.add_argument("--target-pixel-error", type=float, default=0.02,
                        help="mean per-pixel error (adaptive sampling's measure) to reach")  # fmt: skip
    parser.add_argument(
        "--grazing",
        action="store_true",
        help="camera 2 degrees above the floor: half the image is the world",
    )
    parser.add_argument("--no-presets", action="store_true", help="adaptive sampling only")
    args = parser.parse_args(argv)
    start = time.perf_counter()

    log = elapsed_log(start)

    addon.register()
    scene = standard_scene.build(args.material, size=args.size, bounces=BOUNCES,
                                 grazing=args.grazing)  # fmt: skip
    scene.render.engine = "FAST_LERP"
    properties.set_unbiased(scene.fast_lerp)
    log("references")
    fl_reference, _, _ = fast_lerp(scene, args.reference_samples, seed=99)
    cy_reference, _ = cycles_render(scene, args.reference_samples, seed=99)
    rows, floor = [], {}
    if not args.no_presets:
        cy_truth, _ = cycles_render(scene, args.reference_samples, bounces=REFERENCE_BOUNCES,
                                    seed=98)  # fmt: skip
        fl_truth, _, _ = fast_lerp(scene, args.reference_samples, seed=98,
                                   bounces=REFERENCE_BOUNCES)  # fmt: skip
        floor = {"relative_error": metrics.relative_error(fl_truth, cy_truth),
                 "relative_rmse": metrics.relative_rmse(fl_truth, cy_truth)}  # fmt: skip
    log("FAST_LERP series")
    fl = series(lambda n, t: fast_lerp(scene, n, t), fl_reference)
    log("Cycles series")

    def cy_render(n, t):
        image, seconds = cycles_render(scene, n, t)
        return image, seconds, float("nan")

    cy = series(cy_render, cy_reference)
    if not args.no_presets:
        log("presets")
        rows = presets(scene, cy_truth, fl_truth)
    result = {
        "machine": _machine() + " (shared with other jobs)",
        "blender": bpy.app.version_string,
        "scene": f"standard scene{' (grazing camera)' if args.grazing else ''}, "
        f"{args.material}, {args.size}x{args.size}",
        "bounces": BOUNCES,
        "targets": {"relative_rmse": args.target, "pixel_error": args.target_pixel_error},
        "presets": rows,
        "converged_fast_lerp_vs_cycles": floor,
        "minutes": (time.perf_counter() - start) / 60,
    }
    for engine, curves in (("fast_lerp", fl), ("cycles", cy)):
        result[engine] = {"series": curves, "time_to_noise": {
            m: time_to_noise(curves, m, t) for m, t in result["targets"].items()}}  # fmt: skip
    os.makedirs(os.path.join(ROOT, "bench", "results"), exist_ok=True)
    name = "clean_image_grazing.json" if args.grazing else "clean_image.json"
    with open(os.path.join(ROOT, "bench", "results", name), "w") as f:
        json.dump(nan_to_none(result), f, indent=1)
    print(f"\nTime to a noise level ({result['scene']}, {BOUNCES} bounces):")
    print("| engine | noise measure | adaptive off | adaptive on | speed-up |")
    print("| --- | --- | --- | --- | --- |")
    for engine in ("fast_lerp", "cycles"):
        for measure, target in result["targets"].items():
            t = result[engine]["time_to_noise"][measure]
            mark = " (extrapolated)" if t["extrapolated"] else ""
            print(f"| {engine} | {measure} {target:g} | {t['off']:.2f} s | {t['on']:.2f} s | "
                  f"{t['speedup']:.2f}x{mark} |")  # fmt: skip
    if not rows:
        print(f"\n{result['minutes']:.1f} min; {result['machine']}; Blender {result['blender']}")
        return 0
    print(f"\nQuality presets against the converged references ({args.reference_samples} "
          f"samples, {REFERENCE_BOUNCES} bounces, no clamping):")  # fmt: skip
    print(
        "| preset | samples | threshold | bounces | seconds (denoising) | mean spp | "
        "vs Cycles: rel. error / rel. RMSE | vs FAST_LERP: rel. RMSE noisy -> denoised |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['preset']} | {r['samples']} | {r['adaptive_threshold']} | "
              f"{r['max_bounces']}/{r['diffuse_bounces']}/{r['glossy_bounces']} | "
              f"{r['seconds']:.2f} ({r['denoise_seconds']:.2f}) | {r['mean_samples']:.0f} | "
              f"{r['relative_error']:.1%} / {r['relative_rmse']:.1%} | "
              f"{r['own_noisy_relative_rmse']:.1%} -> {r['own_relative_rmse']:.1%} |")  # fmt: skip
    print(
        f"| converged FAST_LERP | {args.reference_samples} | - | {REFERENCE_BOUNCES} | | | "
        f"{floor['relative_error']:.1%} / {floor['relative_rmse']:.1%} | |"
    )
    print(f"\n{result['minutes']:.1f} min; {result['machine']}; Blender {result['blender']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
