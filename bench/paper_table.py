"""The paper's experiment: nine measured BRDFs against their Fast Lerp fits, in FAST_LERP.

For each of nine tabulated materials from ideal diffuse to near mirror (MATERIALS: MERL
tables written from analytic BRDFs by fastlerp_kernel.merl, read back through the reader),
the standard scene (bench/scenes/standard_scene.py: the material on a sphere, a chalk
floor, an area light and a world) is rendered twice by the same engine: with the kernel's
``measured`` material and its table sampling, and with the Fast Lerp fit of that table
(fastlerp_kernel.fit.fit_measured: BRDF space, then the calibration's images) and the lerp
sampler; in NEE and in the paper's BSDF-only mode. Per material it prints:

- the relative error of the fit's converged render against the measured one on the sphere,
  with their noise floor beside it (the paper: under 8%);
- the speed-up of the lerp sampler at equal samples (wall time of a render of the largest
  count; the two renders alternate, best of REPEATS) and at equal noise (the measured
  material's time to the lerp render's relative RMSE at that count, on its trade curve; the
  RMSE of a render from the difference of two seeds, pair_noise; the paper: 1.52x to 1.99x);
- the storage of each: the MERL file's bytes and the kernel's float32 table plus its
  sampling tables, against the fit's four floats (the paper: 33.4 MiB, "34 MB").

Results in bench/results/paper_table.json; README, "The paper's experiment", shows the table.

    HOME=$(mktemp -d) .venv/bin/python -m bench.paper_table [--quick] [--size 64]
        [--samples 16,64,256] [--reference-samples 1024] [--materials chalk,plastic]
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import sys
import tempfile
import time

import bpy
import fastlerp_kernel
import numpy as np
from fastlerp_kernel import fit, materials, merl

import addon
from addon.compare import kernel, metrics
from addon.compare.report_files import nan_to_none
from addon.compare.run import _machine, parse_samples
from bench import elapsed_log, material_subset
from bench.scenes import standard_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS = os.path.join(ROOT, "bench", "results", "paper_table.json")
PAPER = {"speedup": (1.52, 1.99), "relative_error_below": 0.08, "merl_mib": 33.4}
FIT_FLOATS = 4  # colour (3) and s
BOUNCES = 4
REPEATS = 2
MODES = ("nee", "paper")

# name: (the BRDF, what it is), from ideal diffuse to near mirror
MATERIALS = {
    "chalk": (lambda: merl.lambert((0.85, 0.85, 0.82)), "Lambert"),
    "rubber": (lambda: merl.oren_nayar(0.5, (0.25, 0.25, 0.27)), "Oren-Nayar, sigma 0.5"),
    "unglazed clay": (lambda: merl.plastic((0.72, 0.42, 0.3), 0.5), "plastic, alpha 0.5"),
    "plastic": (lambda: merl.plastic((0.8, 0.2, 0.15), 0.1), "plastic, alpha 0.1"),
    "satin": (lambda: merl.ggx(0.25, f0=(0.55, 0.6, 0.8)), "GGX 0.25, Schlick"),
    "brushed metal": (lambda: merl.ggx(0.12, f0=(0.75, 0.75, 0.75)), "GGX 0.12, Schlick"),
    "polished metal": (lambda: merl.ggx(0.05, f0=(0.9, 0.75, 0.45)), "GGX 0.05, Schlick"),
    "chrome": (lambda: merl.near_mirror(0.02, (0.9, 0.9, 0.9)), "GGX 0.02, Schlick"),
    "near mirror": (lambda: merl.near_mirror(0.008, (0.95, 0.64, 0.54)), "GGX 0.008, copper"),
}
QUICK_MATERIALS = ("chalk", "polished metal")


def check_kernel() -> None:
    """The measured material must exist in this kernel: the table compares against it."""
    if "measured" not in materials.KINDS:
        raise SystemExit(
            "bench.paper_table: this kernel has no 'measured' material kind (issue 15's kernel "
            "side); nothing to compare the fit with"
        )


def standard_kernel_scene(size: int):
    """(the standard scene as the kernel renders it, the sphere's material index)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    standard_scene.build("plastic", size=size, bounces=BOUNCES)
    scene = kernel.exported_scene(bpy.context.evaluated_depsgraph_get()).scene
    index = next(i for i, m in enumerate(scene.materials) if m.get("name") == "plastic")
    return scene, index


def with_sphere(scene, index: int, material: dict):
    """The scene prepared (BVH and tables built once, outside the timings) with ``material``
    on the sphere."""
    out = copy.copy(scene)
    out.materials = list(scene.materials)
    out.materials[index] = {**material, "name": "sphere"}
    return fastlerp_kernel.prepare(out)


def timed(prepared, samples: int, mode: str, seed: int):
    """(image, variance of the mean, seconds of the render alone)."""
    start = time.perf_counter()
    result = fastlerp_kernel.render(prepared, samples=samples, max_bounces=BOUNCES, mode=mode,
                                    seed=seed)  # fmt: skip
    seconds = time.perf_counter() - start
    count = np.maximum(result.count, 1).astype(np.float64)[..., None]
    return (result.combined[..., :3].astype(np.float64),
            result.variance.astype(np.float64) / count, seconds)  # fmt: skip


def pair_noise(a, b, reference, mask) -> float:
    """Relative RMSE of one render, from two of independent seeds: sqrt(sum (A - B)^2 / 2 /
    sum R^2) on the sphere (no reference's noise in it, unlike an error against a reference;
    under the Sobol sampler the kernel's variance is a bound, not an estimate)."""
    w = np.asarray(mask, np.float64)[..., None]
    return math.sqrt(float(np.sum(w * (a - b) ** 2)) / 2.0 / float(np.sum(w * reference**2)))


def run_mode(scenes: dict, mask, mode: str, args, log) -> dict:
    """Both materials in one mode: converged references, trade curves, equal-sample times."""
    out = {}
    for key, scene in scenes.items():
        ref, ref_var, _ = timed(scene, args.reference_samples, mode, seed=101)
        out[key] = {"reference": ref, "reference_variance": ref_var, "seconds": [],
                    "relative_rmse": []}  # fmt: skip
    for n in args.samples:
        best, images = {key: math.inf for key in scenes}, {key: [] for key in scenes}
        for repeat in range(REPEATS):
            for key in ("measured", "fast_lerp")[:: 1 if repeat % 2 == 0 else -1]:
                image, _, seconds = timed(scenes[key], n, mode, seed=7 + repeat)
                best[key] = min(best[key], seconds)
                images[key].append(image)
        for key in scenes:
            out[key]["seconds"].append(best[key])
            out[key]["relative_rmse"].append(pair_noise(*images[key], out[key]["reference"], mask))
        log(f"  {mode} {n} spp: measured {best['measured']:.2f} s, "
            f"fast lerp {best['fast_lerp']:.2f} s")  # fmt: skip
    m, f = out["measured"], out["fast_lerp"]
    error = metrics.relative_error(f["reference"], m["reference"], mask)
    floor = metrics.noise_floor(f["reference_variance"], m["reference_variance"], m["reference"],
                                mask)  # fmt: skip
    speedup, target, extrapolated = metrics.equal_noise_speedup(
        f["seconds"], f["relative_rmse"], m["seconds"], m["relative_rmse"]
    )
    return {
        "relative_error": error,
        "noise_floor": floor,
        "equal_spp_speedup": m["seconds"][-1] / f["seconds"][-1],
        "equal_noise_speedup": speedup,
        "equal_noise_target": target,
        "equal_noise_extrapolated": extrapolated,
        "series": {
            key: {"seconds": v["seconds"], "relative_rmse": v["relative_rmse"]}
            for key, v in out.items()
        },  # fmt: skip
    }


def run_material(name: str, base, index, mask, folder: str, args, log) -> dict:
    make, what = MATERIALS[name]
    path = os.path.join(folder, f"{name.replace(' ', '_')}.binary")
    merl.write(path, merl.tabulate(make()))
    brdf = merl.read(path)
    start = time.perf_counter()
    fitted = fit.fit_measured(brdf, **args.fit_options)
    fit_seconds = time.perf_counter() - start
    log(f"{name}: fit s={fitted.smoothness:.4f} colour "
        f"{tuple(round(c, 3) for c in fitted.color)}, residual {fitted.residual:.1%} "
        f"(floor {fitted.noise_floor:.1%}) in {fit_seconds:.0f} s")  # fmt: skip
    lerp = {"type": "lerp", "color": list(fitted.color), "smoothness": fitted.smoothness}
    scenes = {
        "measured": with_sphere(base, index, {"type": "measured", "brdf": brdf}),
        "fast_lerp": with_sphere(base, index, lerp),
    }
    table_bytes, sampling_bytes = brdf.kernel_bytes
    row = {
        "material": name,
        "brdf": what,
        "fit": {
            "color": list(fitted.color),
            "s": fitted.smoothness,
            "residual": fitted.residual,
            "noise_floor": fitted.noise_floor,
            "brdf_residual": fitted.brdf_residual,
            "seconds": fit_seconds,
        },  # fmt: skip
        "storage_bytes": {
            "merl_file": brdf.nbytes,
            "kernel_table": table_bytes,
            "kernel_sampling": sampling_bytes,
            "fast_lerp": 4 * FIT_FLOATS,
        },  # fmt: skip
    }
    for mode in MODES:
        row[mode] = run_mode(scenes, mask, mode, args, log)
        r = row[mode]
        log(f"{name} {mode}: error {r['relative_error']:.1%} (floor {r['noise_floor']:.1%}), "
            f"{r['equal_spp_speedup']:.2f}x equal samples, {r['equal_noise_speedup']:.2f}x "
            f"equal noise")  # fmt: skip
    return row


def times(x) -> str:
    return "n/a" if x is None or x != x else f"{x:.2f}x"


def table(rows: list[dict]) -> str:
    lines = [
        "| material | measured BRDF | fit: colour, s | relative error, NEE / paper (noise floor) "
        "| speed-up, equal samples, NEE / paper | speed-up, equal noise, NEE / paper "
        "| storage: measured (file; kernel) vs fit |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        n, p, st = r["nee"], r["paper"], r["storage_bytes"]
        colour = ", ".join(f"{c:.2f}" for c in r["fit"]["color"])
        mark = {k: "*" if r[k]["equal_noise_extrapolated"] else "" for k in MODES}
        kernel_mib = (st["kernel_table"] + st["kernel_sampling"]) / 2**20
        lines.append(
            f"| {r['material']} | {r['brdf']} | ({colour}), {r['fit']['s']:.4f} "
            f"| {n['relative_error']:.1%} ({n['noise_floor']:.1%}) / "
            f"{p['relative_error']:.1%} ({p['noise_floor']:.1%}) "
            f"| {times(n['equal_spp_speedup'])} / {times(p['equal_spp_speedup'])} "
            f"| {times(n['equal_noise_speedup'])}{mark['nee']} / "
            f"{times(p['equal_noise_speedup'])}{mark['paper']} "
            f"| {st['merl_file'] / 2**20:.1f} MiB; {kernel_mib:.1f} MiB vs "
            f"{st['fast_lerp']} bytes |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: two materials, tiny images, few samples (~1 min)")  # fmt: skip
    parser.add_argument("--size", type=int, default=64)
    parser.add_argument("--samples", type=parse_samples, default=(16, 64, 256))
    parser.add_argument("--reference-samples", type=int, default=1024)
    parser.add_argument("--materials", help="comma-separated subset of the nine")
    parser.add_argument("--output", default=RESULTS, help="the JSON results file")
    args = parser.parse_args(argv)
    names = list(MATERIALS)
    args.fit_options = {}
    if args.quick:
        names = list(QUICK_MATERIALS)
        args.size, args.samples, args.reference_samples = 24, (4, 16), 128
        args.fit_options = {"size": 16, "samples": 16, "reference_samples": 64}
    if args.materials:
        names = material_subset(parser, args.materials, MATERIALS)
    check_kernel()
    start = time.perf_counter()

    log = elapsed_log(start)

    addon.register()
    base, index = standard_kernel_scene(args.size)
    mask = kernel.coverage(base)[..., index]
    with tempfile.TemporaryDirectory() as folder:
        rows = [run_material(name, base, index, mask, folder, args, log) for name in names]
    summary = {
        "machine": _machine(),
        "resolution": [args.size, args.size],
        "samples": list(args.samples),
        "reference_samples": args.reference_samples,
        "max_bounces": BOUNCES,
        "quick": args.quick,
        "minutes": (time.perf_counter() - start) / 60,
        "paper": PAPER,
        "materials": rows,
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with open(args.output, "w") as f:
        json.dump(nan_to_none(summary), f, indent=1)
    print()
    print(table(rows))
    print(f"\n{summary['minutes']:.1f} min; {summary['machine']}; {args.size}x{args.size}, "
          f"series {list(args.samples)}, references {args.reference_samples} samples; paper: "
          f"{PAPER['speedup'][0]}-{PAPER['speedup'][1]}x, error under 8%, "
          f"{PAPER['merl_mib']} MiB per material; * = equal noise extrapolated")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
