"""The proxy's accuracy on scenes: FAST_LERP against Cycles with the calibrated proxy (the
Fast Lerp node as shipped: its cap proxy), with the bent GGX proxy (the node's EEVEE half,
calibration.TABLE, which Cycles rendered before the caps) and with the single-lobe proxy
(bench/single_lobe.py), in the same run.

Scenes: the nine standard materials (bench/scenes/standard_scene.py, one per render), and
an unseen scene the calibration never saw: four spheres (s = 0.15, 0.35, 0.6, 0.9) under a
small point light (radius 0.25 m) beside a rectangle light. For each Fast Lerp material
the paper's relative error sum|FAST_LERP - Cycles| / sum|Cycles| over the pixels it
covers, with the noise floor of the two renders (bench/calibrate.measure).

--eevee-samples N adds EEVEE rendering the calibrated proxy (addon/compare/eevee.py) at N
anti-aliasing samples: its error against FAST_LERP (noise floor FAST_LERP's alone, an EEVEE
render repeats exactly) and against Cycles' render of the same proxy, EEVEE's own share.

    HOME=$(mktemp -d) .venv/bin/python -m bench.proxy_accuracy [--size 32] [--samples 2048]
        [--cycles-samples 1024] [--eevee-samples 16] [--only standard] [--write]

--write stores bench/results/proxy_accuracy.json, each row with its run's settings (with --only,
beside the other groups' rows of earlier runs).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import bpy
import numpy as np

import addon
from addon import calibration, nodes
from addon.compare import cycles, eevee, kernel, metrics
from bench import calibrate, elapsed_log, single_lobe
from bench.scenes import bpy_scene, standard_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS_PATH = os.path.join(ROOT, "bench", "results", "proxy_accuracy.json")
BOUNCES = 4
UNSEEN_SMOOTHNESS = (0.15, 0.35, 0.6, 0.9)
SETUP_SMOOTHNESS = (0.3, 0.6, 0.9)  # the sphere's s in each calibration set-up (--only setups)


def unseen_scene(size: int):
    """Four spheres under a small point light (0.25 m) beside a 2 x 0.5 m rectangle light."""
    scene = bpy_scene.empty_scene(2 * size, size)
    for i, s in enumerate(UNSEEN_SMOOTHNESS):
        mat = bpy_scene.material(f"s = {s:g}", "fast_lerp", (0.75, 0.7, 0.65), s)
        bpy_scene.add_sphere(f"Ball {i}", mat, (2.3 * i - 3.45, 0.0, 1.0), 1.0, 64)
    floor = bpy_scene.material("floor", "fast_lerp", (0.4, 0.4, 0.4), 0.0)
    bpy_scene.add_plane("Floor", floor, 40.0)
    bpy_scene.add_point_light("Point", (-1.5, -2.5, 3.0), 600.0, 0.25)
    area = bpy_scene.add_area_light("Strip", (3.0, 2.5, 3.5), (0.0, 0.0, 1.0), 300.0, 2.0)
    area.data.shape, area.data.size_y = "RECTANGLE", 0.5
    bpy_scene.set_world((0.6, 0.7, 0.9), 0.1)
    bpy_scene.camera_on_sphere(11.0, 14.0, (0.0, 0.0, 0.9), 50.0)
    return scene


def cycles_pair(scene, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Two Cycles renders of half the samples each, seeds 21 and 22."""
    half = max(1, samples // 2)
    with cycles.unbiased_settings(scene, BOUNCES):
        a, _ = cycles.render(scene, half, 21)
        b, _ = cycles.render(scene, half, 22)
    return a[..., :3].astype(np.float64), b[..., :3].astype(np.float64)


def measure_scene(label: str, scene, args, log) -> list[dict]:
    exported = kernel.exported_scene(bpy.context.evaluated_depsgraph_get()).scene
    masks = kernel.coverage(exported)
    fast_lerp, variance, _ = kernel.render(exported, args.samples, seed=11,
                                           max_bounces=BOUNCES, mode="nee")  # fmt: skip
    calibrated = cycles_pair(scene, args.cycles_samples)
    lerp_nodes = [n for mat in bpy.data.materials if mat.node_tree
                  for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeFastLerp"]  # fmt: skip
    shipped = [n.node_tree for n in lerp_nodes]
    ggx_tree = nodes.proxy_tree_of(calibration.TABLE, "Proxy GGX alone", cap_table=None)
    for n in lerp_nodes:
        n.node_tree = ggx_tree
    ggx = cycles_pair(scene, args.cycles_samples)
    for n, tree in zip(lerp_nodes, shipped, strict=True):
        n.node_tree = tree
    if args.eevee_samples:
        with eevee.reference_settings(scene):
            rasterised, seconds = eevee.render(scene, args.eevee_samples)
        rasterised = rasterised[..., :3].astype(np.float64)
        log(f"{label}: EEVEE {args.eevee_samples} samples in {seconds:.1f} s")
    for mat in bpy.data.materials:
        if mat.node_tree and any(n.bl_idname == "ShaderNodeFastLerp" for n in mat.node_tree.nodes):
            single_lobe.use_in_material(mat)
    single = cycles_pair(scene, args.cycles_samples)
    rows = []
    for index, material in enumerate(exported.materials):
        s = material.get("smoothness")
        if material["type"] != "lerp" or material["name"] == "floor" or masks[..., index].sum() < 4:
            continue
        mask = masks[..., index]
        new, floor = calibrate.measure(fast_lerp, variance, *calibrated, mask)
        old, old_floor = calibrate.measure(fast_lerp, variance, *single, mask)
        bent, _ = calibrate.measure(fast_lerp, variance, *ggx, mask)
        row = {"scene": label, "material": material["name"], "s": s, "single_lobe": old,
               "bent_ggx": bent, "calibrated": new, "noise_floor": floor,
               "pixels": float(mask.sum())}  # fmt: skip
        log(f"{label} / {material['name']} (s = {s:g}): single lobe {old:.2%}, bent GGX "
            f"{bent:.2%}, calibrated (caps) {new:.2%}, noise floor {floor:.2%}")  # fmt: skip
        if args.eevee_samples:
            row["eevee"], row["eevee_noise_floor"] = calibrate.measure(
                fast_lerp, variance, rasterised, rasterised, mask
            )
            row["eevee_vs_cycles"] = metrics.relative_error(
                rasterised, 0.5 * (calibrated[0] + calibrated[1]), mask
            )
            log(f"{label} / {material['name']}: EEVEE {row['eevee']:.2%} (noise floor "
                f"{row['eevee_noise_floor']:.2%}), EEVEE vs Cycles {row['eevee_vs_cycles']:.2%}")  # fmt: skip
        rows.append(row)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", type=int, default=32, help="image height in pixels")
    parser.add_argument("--samples", type=int, default=2048, help="FAST_LERP samples per pixel")
    parser.add_argument("--cycles-samples", type=int, default=1024, help="Cycles samples")
    parser.add_argument("--eevee-samples", type=int, default=0,
                        help="also EEVEE at this many samples (0: none)")  # fmt: skip
    parser.add_argument("--only", choices=("standard", "unseen", "setups"),
                        help="one set: the standard scene, the unseen scene, or the "
                        "calibration set-ups (bench/calibrate.SETUPS at SETUP_SMOOTHNESS, "
                        "not in the default run)")  # fmt: skip
    parser.add_argument("--write", action="store_true", help="store bench/results/...json")
    args = parser.parse_args(argv)
    start = time.perf_counter()

    log = elapsed_log(start)

    addon.register()
    rows = []
    if args.only in (None, "standard"):
        for name, (s, _) in standard_scene.MATERIALS.items():
            if 0.0 < s < 1.0:
                scene = standard_scene.build(name, size=args.size, bounces=BOUNCES)
                rows += measure_scene("standard", scene, args, log)
    if args.only in (None, "unseen"):
        rows += measure_scene("unseen small point light", unseen_scene(args.size), args, log)
    if args.only == "setups":
        for name in calibrate.SETUPS:
            for s in SETUP_SMOOTHNESS:
                scene, _, lerp = calibrate.build_setup(name, args.size)
                scene.render.resolution_x = scene.render.resolution_y = args.size
                bpy_scene.shader_node(lerp).inputs["Smoothness"].default_value = s
                rows += measure_scene(f"set-up {name}", scene, args, log)
    eevee_header = f" {'EEVEE':>7} {'floor':>7} {'EE-Cyc':>7}" if args.eevee_samples else ""
    print(f"\n{'scene':>26} {'material':>16} {'s':>5} {'single':>7} {'GGX':>7} {'caps':>7} "
          f"{'floor':>7}" + eevee_header)  # fmt: skip
    for r in rows:
        eevee_columns = (
            f" {r['eevee']:7.2%} {r['eevee_noise_floor']:7.2%} {r['eevee_vs_cycles']:7.2%}"
            if args.eevee_samples else ""
        )  # fmt: skip
        print(f"{r['scene']:>26} {r['material']:>16} {r['s']:5.2f} {r['single_lobe']:7.2%} "
              f"{r['bent_ggx']:7.2%} {r['calibrated']:7.2%} {r['noise_floor']:7.2%}"
              f"{eevee_columns}")  # fmt: skip
    elapsed = time.perf_counter() - start
    machine = f"{platform.machine()}, {os.cpu_count()} cores"
    print(f"\n{elapsed / 60:.1f} min on {machine}, Blender {bpy.app.version_string}")
    if args.write:
        run = {"size": args.size, "fast_lerp_samples": args.samples,
               "cycles_samples": args.cycles_samples, "eevee_samples": args.eevee_samples,
               "bounces": BOUNCES, "table": calibration.VERSION, "machine": machine,
               "minutes": elapsed / 60}  # fmt: skip
        rows = [{**r, "run": run} for r in rows]  # --only keeps other runs' rows beside these
        result = {**run, "rows": rows}
        if args.only and os.path.exists(RESULTS_PATH):
            with open(RESULTS_PATH) as f:
                group = {"standard": "standard", "unseen": "unseen", "setups": "set-up"}[args.only]
                kept = [r for r in json.load(f)["rows"] if not r["scene"].startswith(group)]
            result["rows"] = kept + rows
        with open(RESULTS_PATH, "w") as f:
            json.dump(result, f, indent=1)
        print(f"wrote {RESULTS_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
