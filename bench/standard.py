"""The standard benchmark: the nine materials of bench/scenes/standard_scene.py compared with Cycles.

For each material, the standard scene (the material on a sphere, a chalk floor,
an area light and a world) goes through ``fast_lerp compare`` in this process;
the full reports land in out/standard/<material>/ (not committed), the summary in
bench/results/standard.json and the trade curves of all nine in
bench/results/trade_curves.png (with --mode paper: out/standard_paper/,
standard_paper.json, trade_curves_paper.png). Prints the README's results table.

    HOME=$(mktemp -d) .venv/bin/python -m bench.standard [--size 96] [--mode nee|paper]
                      [--samples 16,32,64,128,256] [--reference-samples 4096] [--series-seeds 4]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import addon
from addon.compare.run import CompareOptions, compare, parse_samples, run_to_end
from bench import elapsed_log, material_subset
from bench.scenes import standard_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

RESULTS = os.path.join(ROOT, "bench", "results")
# One measured BRDF of the MERL database: 90 x 90 x 180 bins x 3 colours x 8-byte doubles.
MERL_BYTES = 90 * 90 * 180 * 3 * 8
FAST_LERP_FLOATS = 4  # colour (3) and smoothness
PAPER = "1.52x to 1.99x faster than the conventional sampler, relative error under 8%"


def run_material(name: str, args, log) -> dict:
    scene = standard_scene.build(name, size=args.size, bounces=4)
    scene.fast_lerp.mode = args.mode.upper()
    out = os.path.join(ROOT, "out", f"standard{args.suffix}", name.replace(" ", "_"))
    options = CompareOptions(
        samples=args.samples, reference_samples=args.reference_samples, cycles_seeds=4,
        series_seeds=args.series_seeds,
    )  # fmt: skip
    report = run_to_end(
        compare(scene, out, options),
        lambda fraction, message: log(f"{name}: [{fraction:5.1%}] {message}"),
    )
    sphere = next(m for m in report["materials"] if m["name"] == name)
    return {"material": name, "report": os.path.relpath(out, ROOT), **sphere}


def plot(results: list[dict], path: str, mode: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    fig, axes = plt.subplots(3, 3, figsize=(10, 8.4), squeeze=False)
    styles = {"fast_lerp": ("C0", "o", "FAST_LERP"), "cycles": ("C3", "s", "Cycles"),
              "kernel_ggx": ("C2", "^", "kernel GGX")}  # fmt: skip
    for ax, r in zip(axes.flat, results, strict=False):
        for engine, series in r["engines"].items():
            colour, marker, label = styles[engine]
            ax.loglog(series["seconds"], series["relative_rmse"], marker=marker, color=colour,
                      label=label, markersize=4)  # fmt: skip
        ax.set_title(f"{r['material']} (s = {r['s']:g})", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("seconds", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("relative RMSE (sphere)", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Noise against time on the standard scene (Fast Lerp mode {mode})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=64)
    plt.close(fig)


def times(x) -> str:
    return "n/a" if x is None or x != x else f"{x:.2f}x"


def table(results: list[dict]) -> str:
    lines = [
        "| material | s | relative error vs Cycles (noise floor) | speed-up, equal samples | "
        "speed-up, equal noise | vs kernel GGX: equal samples / equal noise | storage |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in results:
        ggx = r["kernel_ggx"]
        mark = "*" if r["equal_noise_extrapolated"] else ""
        lines.append(
            f"| {r['material']} | {r['s']:g} | {r['relative_error']:.1%} ({r['noise_floor']:.1%}) "
            f"| {times(r['equal_spp_speedup'])} | {times(r['equal_noise_speedup'])}{mark} "
            f"| {times(ggx['equal_spp_speedup'])} / {times(ggx['equal_noise_speedup'])} "
            f"| {FAST_LERP_FLOATS} floats ({4 * FAST_LERP_FLOATS} bytes) |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", type=int, default=96)
    parser.add_argument("--samples", type=parse_samples, default=(16, 32, 64, 128, 256))
    parser.add_argument("--reference-samples", type=int, default=4096)
    parser.add_argument("--series-seeds", type=int, default=4,
                        help="renders of independent seeds per trade-curve point (one render's "
                             "noise over a highlight is itself a noisy figure)")  # fmt: skip
    parser.add_argument("--materials", help="comma-separated subset of the nine")
    parser.add_argument("--mode", choices=("nee", "paper"), default="nee",
                        help="Fast Lerp light transport (paper: BSDF sampling only, the paper's)")  # fmt: skip
    args = parser.parse_args(argv)
    args.suffix = "" if args.mode == "nee" else f"_{args.mode}"
    names = list(standard_scene.MATERIALS)
    if args.materials:
        names = material_subset(parser, args.materials, standard_scene.MATERIALS)
    start = time.perf_counter()

    log = elapsed_log(start)

    addon.register()
    results = [run_material(name, args, log) for name in names]
    os.makedirs(RESULTS, exist_ok=True)
    with open(os.path.join(ROOT, results[0]["report"], "report.json")) as f:
        first = json.load(f)
    summary = {
        "machine": first["machine"],
        "blender": first["blender"],
        "resolution": first["resolution"],
        "samples": first["samples"],
        "reference_samples": first["reference_samples"],
        "series_seeds": first.get("series_seeds", 1),
        "max_bounces": first["max_bounces"],
        "mode": first["mode"],
        "minutes": (time.perf_counter() - start) / 60,
        "paper": PAPER,
        "storage_bytes": {"fast_lerp": 4 * FAST_LERP_FLOATS, "merl_measured_brdf": MERL_BYTES},
        "materials": [{k: v for k, v in r.items() if k not in ("mask",)} for r in results],
    }
    from addon.compare.report_files import nan_to_none

    with open(os.path.join(RESULTS, f"standard{args.suffix}.json"), "w") as f:
        json.dump(nan_to_none(summary), f, indent=1)
    if len(results) == len(standard_scene.MATERIALS):
        plot(results, os.path.join(RESULTS, f"trade_curves{args.suffix}.png"), args.mode)
    print()
    print(table(results))
    print(f"\n{summary['minutes']:.1f} min; {first['machine']}; Blender {first['blender']}; "
          f"{first['resolution'][0]}x{first['resolution'][1]}, series {first['samples']}, "
          f"{first.get('series_seeds', 1)} seeds a point, references {first['reference_samples']} "
          f"samples")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
