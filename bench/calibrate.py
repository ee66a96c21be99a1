"""Fit the Cycles proxy of the Fast Lerp node (addon/calibration.py: a diffuse and two
Multiscatter GGX lobes whose weights follow the incidence) to FAST_LERP on renders.

Method (README, "Calibration"): a sphere on a dark floor is rendered under the lighting
set-ups of SETUPS, which between them show the surface at every angle of incidence.
FAST_LERP renders the sphere at each smoothness knot s; Cycles renders it once per
roughness of a grid with a Multiscatter GGX Glossy BSDF, once with a Diffuse BSDF and
once with an emission of N . Incoming (each pixel's incidence). Cycles is linear in a
Mix Shader's factor, so any proxy's image is the per-pixel blend of those images with
its weights at that pixel's incidence (between grid roughnesses the Glossy image is
interpolated linearly). For each s the proxy's columns minimise the mean over the
set-ups of the paper's relative error sum|FAST_LERP - Cycles| / sum|Cycles| over the
sphere's pixels (weighted by coverage), in the stages of STAGES, each kept only where it
lowers that error by TERM_GAIN. Finally Cycles renders the Fast Lerp node with the
fitted table and the single-lobe proxy at every s (two seeds, for its noise); the
residuals printed and stored are measured on those renders, beside the noise floor.

Every lobe's roughness is at least roughness_floor(s), that of the GGX lobe nearest the
lerp lobe at normal incidence (or the single-lobe proxy's where that is sharper).

Usage (bpy module, HOME in a temporary folder):
    HOME=$(mktemp -d) .venv/bin/python -m bench.calibrate [--write] [--cache DIR]
        [--workers N | --scheduler tcp://HOST:8786] [--knots 0,0.5,1] [--setups world,sun]
    HOME=$(mktemp -d) .venv/bin/python -m bench.calibrate --lobe-space [--write]
--lobe-space fits the lobes instead of images (bench/lobe_fit.py, the shipped table: about
5 minutes, no renders, no verification; bench/proxy_accuracy.py verifies it on renders).
--write rewrites addon/calibration_table.py, the table block of osl/fast_lerp.osl and
bench/results/calibration.json (calibration_lobe_space.json with --lobe-space; --json PATH
writes the results elsewhere). --workers and
--scheduler render on the farm's Dask cluster (README, Render farm); by default the
renders run in this process. The table's settings (README) take about 35 minutes on the
2-core development machine with the renders, 12 from their cache; the defaults several times that.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import re
import sys
import time

import bpy
import numpy as np
import scipy.optimize

import addon
from addon import calibration, nodes
from addon.compare import cycles, kernel, metrics
from bench import cap_fit, elapsed_log, lobe_fit, single_lobe
from bench.scenes import bpy_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

KNOTS = tuple(round(0.05 * i, 2) for i in range(21))
ROUGHNESS_GRID = (
    0.0, 0.02, 0.045, 0.08, 0.125, 0.175, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.6,
    0.7, 0.85, 1.0,
)  # fmt: skip
BOUNCES = 4
SPHERE_COLOR = (0.8, 0.8, 0.8)
FLOOR_COLOR = (0.25, 0.25, 0.25)
# light: (kind, location or direction toward the sun, power W or strength W/m^2, size:
# area side m, point radius m, sun angle degrees)
SETUPS = {
    "world": {"world": 1.0, "light": None},
    "large area light": {"world": 0.03, "light": ("area", (3.5, -3.0, 4.5), 400.0, 4.0)},
    "small area light": {"world": 0.03, "light": ("area", (-3.5, 3.0, 3.0), 150.0, 1.0)},
    "small point light": {"world": 0.03, "light": ("point", (-3.0, -2.5, 2.5), 300.0, 0.05)},
    "sun": {"world": 0.03, "light": ("sun", (2.0, 3.0, 1.6), 3.0, 3.0)},
}
TABLE_PATH = os.path.join(ROOT, "addon", "calibration_table.py")
OSL_PATH = os.path.join(ROOT, "osl", "fast_lerp.osl")
RESULTS_PATH = os.path.join(ROOT, "bench", "results", "calibration.json")
LOBE_RESULTS_PATH = os.path.join(ROOT, "bench", "results", "calibration_lobe_space.json")
CAP_TABLE_PATH = os.path.join(ROOT, "addon", "calibration_cap_table.py")
CAP_RESULTS_PATH = os.path.join(ROOT, "bench", "results", "calibration_caps.json")


def build_setup(name: str, size: int):
    """The set-up's scene; returns (scene, sphere object, Fast Lerp material)."""
    setup = SETUPS[name]
    scene = bpy_scene.empty_scene(size, size)
    lerp = bpy_scene.material("Sphere", "fast_lerp", SPHERE_COLOR, 0.5)
    sphere = bpy_scene.add_sphere("Sphere", lerp, (0.0, 0.0, 1.0), 1.0, 128)
    bpy_scene.add_plane("Floor", bpy_scene.material("Floor", "diffuse", FLOOR_COLOR), 40.0)
    bpy_scene.camera_on_sphere(6.0, 12.0, (0.0, 0.0, 1.0), 95.0)
    bpy_scene.set_world((1.0, 1.0, 1.0), setup["world"])
    if setup["light"] is not None:
        kind, location, power, light_size = setup["light"]
        if kind == "area":
            bpy_scene.add_area_light("Light", location, (0.0, 0.0, 1.0), power, light_size)
        elif kind == "point":
            bpy_scene.add_point_light("Light", location, power, light_size)
        else:
            bpy_scene.add_sun("Light", location, power, light_size)
    return scene, sphere, lerp


def incidence_material():
    """Emission (N . Incoming, 1, 0): renders mu = cos(theta_o) times coverage, and coverage."""
    mat = bpy.data.materials.new("Incidence")
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    geometry = nodes.new("ShaderNodeNewGeometry")
    dot = nodes.new("ShaderNodeVectorMath")
    dot.operation = "DOT_PRODUCT"
    links.new(geometry.outputs["Normal"], dot.inputs[0])
    links.new(geometry.outputs["Incoming"], dot.inputs[1])
    rgb = nodes.new("ShaderNodeCombineColor")
    links.new(dot.outputs["Value"], rgb.inputs[0])
    rgb.inputs[1].default_value = 1.0
    emission = nodes.new("ShaderNodeEmission")
    links.new(rgb.outputs[0], emission.inputs["Color"])
    out = nodes.new("ShaderNodeOutputMaterial")
    links.new(emission.outputs[0], out.inputs["Surface"])
    return mat


def proxy_material(roughness: float, diffuse_mix: float):
    """Mix(Glossy Multiscatter GGX(r), Diffuse, m): the node's proxy at one s, as plain nodes."""
    mat = bpy_scene.material("Proxy", "glossy", SPHERE_COLOR, roughness)
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    glossy = bpy_scene.shader_node(mat)
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*SPHERE_COLOR, 1.0)
    mix = nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = diffuse_mix
    links.new(glossy.outputs[0], mix.inputs[1])
    links.new(diffuse.outputs[0], mix.inputs[2])
    links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    return mat


class Setup:
    """One lighting set-up in the current file: its scene and sphere."""

    def __init__(self, name: str, size: int, threads: int = 0):
        self.name = name
        self.scene, self.sphere, _ = build_setup(name, size)
        if threads:
            self.scene.render.threads_mode, self.scene.render.threads = "FIXED", threads

    def kernel_scene(self):
        """(the kernel scene with the Fast Lerp sphere, the sphere's material index)."""
        scene = kernel.exported_scene(bpy.context.evaluated_depsgraph_get()).scene
        index = next(i for i, m in enumerate(scene.materials) if m["name"] == "Sphere")
        return scene, index

    def cycles(self, mat, samples: int, seed: int) -> np.ndarray:
        """Cycles' RGB image with ``mat`` on the sphere."""
        self.sphere.data.materials[0] = mat
        with cycles.unbiased_settings(self.scene, BOUNCES):
            image, _ = cycles.render(self.scene, samples, seed)
        return image[..., :3].astype(np.float64)

    def incidence(self) -> np.ndarray:
        """Per pixel, the mean cos(theta_o) over the sphere's part of the pixel (0 off it)."""
        hidden = [o for o in self.scene.objects if o is not self.sphere and o.type != "CAMERA"]
        world = self.scene.world.node_tree.nodes["Background"].inputs["Strength"]
        saved, material = world.default_value, self.sphere.data.materials[0]
        for obj in hidden:
            obj.hide_render = True
        world.default_value = 0.0
        try:
            image = self.cycles(incidence_material(), 64, seed=5)
        finally:
            for obj in hidden:
                obj.hide_render = False
            world.default_value = saved
            self.sphere.data.materials[0] = material
        coverage = image[..., 1]
        return np.where(coverage > 1e-3, image[..., 0] / np.maximum(coverage, 1e-3), 0.0)


def fit_items(knots) -> list[tuple]:
    """The renders the fit needs of each set-up (items of render_items)."""
    return [("incidence",), *[("fast_lerp", s) for s in knots],
            *[("glossy", r) for r in ROUGHNESS_GRID], ("diffuse",)]  # fmt: skip


def item_keys(item) -> tuple[str, ...]:
    """The keys of an item's images in a set-up's data."""
    kind = item[0]
    if kind == "incidence":
        return ("mask", "mu")
    if kind == "fast_lerp":
        return (f"fl_{item[1]:g}", f"flvar_{item[1]:g}")
    if kind == "glossy":
        return (f"ggx_{item[1]:g}",)
    return ("diffuse",) if kind == "diffuse" else (item[1],)


def render_items(name: str, size: int, items, samples: int, cycles_samples: int,
                 threads: int = 0, log=None) -> dict:  # fmt: skip
    """The images of ``items`` of set-up ``name`` at size x size: {key (item_keys): array}.

    An item is ("incidence",) (the sphere's coverage and incidence), ("fast_lerp", s),
    ("glossy", r) or ("diffuse",) (Cycles at cycles_samples), or ("proxy", key, s, spec,
    seed) (Cycles renders the proxy at s, spec ("table", knots, columns) the Fast Lerp node
    built from that table, ("single", r, m) the single-lobe mix, at cycles_samples). Every
    image is a pure function of its item and the settings, whichever process renders it and
    with whatever other items: the farm's tasks (--scheduler, --workers) render chunks."""
    setup = Setup(name, size, threads)
    exported, trees, out = None, {}, {}
    for item in items:
        start = time.perf_counter()
        kind = item[0]
        if kind in ("incidence", "fast_lerp") and exported is None:
            exported = setup.kernel_scene()
        if kind == "incidence":
            scene, index = exported
            out["mask"] = kernel.coverage(scene, threads=threads)[..., index]
            out["mu"] = setup.incidence()
        elif kind == "fast_lerp":
            scene, index = exported
            scene.materials[index]["smoothness"] = item[1]
            out[f"fl_{item[1]:g}"], out[f"flvar_{item[1]:g}"], _ = kernel.render(
                scene, samples, seed=11, max_bounces=BOUNCES, mode="nee", threads=threads
            )
        elif kind in ("glossy", "diffuse"):
            args = (SPHERE_COLOR, item[1]) if kind == "glossy" else (SPHERE_COLOR,)
            mat = bpy_scene.material(kind.title(), kind, *args)
            out[item_keys(item)[0]] = setup.cycles(mat, cycles_samples, seed=3)
        elif kind == "proxy":
            _, key, s, spec, seed = item
            if spec[0] == "table":
                fitted = calibration.ProxyTable(spec[1], spec[2])
                if fitted.version not in trees:
                    trees[fitted.version] = nodes.proxy_tree_of(fitted, f"Proxy {fitted.version}",
                                                                cap_table=None)  # fmt: skip
                mat = fast_lerp_proxy_material(trees[fitted.version], s)
            else:
                mat = proxy_material(spec[1], spec[2])
            out[key] = setup.cycles(mat, cycles_samples, seed=seed)
        else:
            raise ValueError(f"unknown calibration render {item!r}")
        if log is not None:
            log(f"{name}: {' '.join(f'{v:g}' if isinstance(v, float) else str(v) for v in item[:3])}"
                f" {time.perf_counter() - start:.1f} s")  # fmt: skip
    return out


CHUNK = 6  # items per farm task: a task rebuilds its set-up's scene, about a second


@contextlib.contextmanager
def farm(args, log):
    """(FarmOptions, the open cluster's (client, threads)) for the whole run (--scheduler,
    else --workers N local workers); None without either: the renders run in this process."""
    if not (args.scheduler or args.workers):
        yield None
        return
    from addon.farm.run import FarmError, FarmOptions, connect

    options = FarmOptions(blend="", frames=None, out="", scheduler=args.scheduler,
                          workers=args.workers, retries=args.retries)  # fmt: skip
    try:
        with connect(options, log) as cluster:
            yield options, cluster
    except FarmError as exc:
        raise SystemExit(f"bench.calibrate: {exc}") from None


def render_all(requests: dict, args, log, cluster=None) -> dict:
    """{set-up: {key: array}} of {set-up: [items]}: in this process, or on the farm's
    ``cluster`` (from ``farm``) as tasks of CHUNK items."""
    if cluster is None:
        return {name: render_items(name, args.size, items, args.samples, args.cycles_samples,
                                   log=log) for name, items in requests.items() if items}  # fmt: skip
    from addon.farm.run import run_calls

    calls = [
        (f"{name} {i // CHUNK + 1}", "bench.calibrate", "render_items",
         (name, args.size, items[i : i + CHUNK], args.samples, args.cycles_samples))
        for name, items in requests.items()
        for i in range(0, len(items), CHUNK)
    ]  # fmt: skip
    if not calls:
        return {}
    log(f"{len(calls)} render tasks on the farm")
    options, connection = cluster
    results = run_calls(options, calls, log, cluster=connection)
    out: dict = {}
    for (label, *_), result in zip(calls, results, strict=True):
        if isinstance(result, str):
            raise SystemExit(f"bench.calibrate: the renders of {label} failed: {result}")
        out.setdefault(label.rsplit(" ", 1)[0], {}).update(result)
    return out


def cache_path(args, name: str, verify: bool = False) -> str | None:
    """The cache file of a set-up's fit renders, or of its verification renders."""
    samples = () if verify else (args.samples,)
    parts = ("verify_" * verify + name.replace(" ", "_"), args.size, *samples, args.cycles_samples)
    return os.path.join(args.cache, "_".join(map(str, parts)) + "_v2.npz") if args.cache else None


def render_setups(args, log, cluster=None) -> tuple[dict, bool]:
    """Each set-up's images for the fit (fit_items), from the cache where it has them; and
    whether the cache had them all."""
    data, requests = {}, {}
    for name in args.setups:
        path = cache_path(args, name)
        data[name] = dict(np.load(path)) if path and os.path.exists(path) else {}
        requests[name] = [i for i in fit_items(args.knots)
                          if any(k not in data[name] for k in item_keys(i))]  # fmt: skip
        if not requests[name] and path:
            log(f"{name}: renders from {path}")
    # In this process a set-up at a time, each cached as soon as it is rendered.
    batches = [requests] if cluster else [{name: items} for name, items in requests.items()]
    for batch in batches:
        for name, images in render_all(batch, args, log, cluster).items():
            data[name].update(images)
            path = cache_path(args, name)
            if path:
                os.makedirs(args.cache, exist_ok=True)
                np.savez(path, **data[name])
    return data, not any(requests.values())


def glossy_image(data: dict, r: float) -> np.ndarray:
    """The Glossy image at roughness r, interpolated linearly between grid roughnesses."""
    grid = ROUGHNESS_GRID
    r = min(max(float(r), 0.0), 1.0)
    i = min(max(np.searchsorted(grid, r, side="right") - 1, 0), len(grid) - 2)
    t = (r - grid[i]) / (grid[i + 1] - grid[i])
    return (1.0 - t) * data[f"ggx_{grid[i]:g}"] + t * data[f"ggx_{grid[i + 1]:g}"]


# The proxy's parameters at one knot, in the order the fit varies them, with their ranges.
PARAMETERS = {
    "ROUGHNESS": (0.0, 1.0),
    "DIFFUSE_MIX": (0.0, 1.0),
    "DIFFUSE_SLOPE": (-1.0, 1.0),
    "ROUGHNESS_2": (0.0, 1.0),
    "GLOSSY_2": (0.0, 1.0),
    "GLOSSY_2_SLOPE": (-1.0, 1.0),
}
# Terms added one at a time; each is kept only where it lowers the error by TERM_GAIN.
STAGES = {
    "single lobe": ("ROUGHNESS", "DIFFUSE_MIX"),
    "incidence diffuse": ("ROUGHNESS", "DIFFUSE_MIX", "DIFFUSE_SLOPE"),
    "second lobe": tuple(PARAMETERS),
}
TERM_GAIN = 0.005
# The image fit leaves the glossy normals unbent (its lobe images are at n): only the lobe-space
# fit (bench/lobe_fit.py) bends them.
UNUSED = {"DIFFUSE_SLOPE": 0.0, "GLOSSY_2": 0.0, "GLOSSY_2_SLOPE": 0.0, "BEND": 0.0,
          "BEND_SLOPE": 0.0, "BEND_2": 0.0, "BEND_2_SLOPE": 0.0}  # fmt: skip


def clipped(params: dict, floor: float = 0.0) -> dict:
    """The parameters held to their PARAMETERS ranges, the roughnesses to at least ``floor``;
    those the image fit does not fit (the bends, UNUSED) pass unchanged."""
    low = {"ROUGHNESS": floor, "ROUGHNESS_2": floor}
    return {k: min(max(float(v), PARAMETERS[k][0], low.get(k, 0.0)), PARAMETERS[k][1])
            if k in PARAMETERS else float(v) for k, v in params.items()}  # fmt: skip


def roughness_floor(s: float) -> float:
    """The least roughness of the proxy's lobes: that of the GGX lobe nearest the lerp lobe at
    normal incidence (bench/lobe_distance.py, L1), or the single-lobe proxy's where that is
    sharper (s <= 0.4 and s >= 0.8 with this table's single lobe). Without it the fit
    on 24-pixel images made the second lobe a near-mirror (roughness 0-0.06), which a pixel
    spanning several degrees of normals cannot tell from the lerp lobe's spike but a larger
    image shows as sharp reflections the lerp lobe does not have (README, Calibration)."""
    from bench import lobe_distance

    return min(lobe_distance.nearest_ggx_roughness(s, 0.0), single_lobe.roughness(s))


def proxy_image(data: dict, p: dict) -> np.ndarray:
    """The proxy's image, blended per pixel from the lobe images with the weights of
    calibration.ProxyTable at that pixel's mean incidence (Cycles is linear in a Mix
    Shader's factor; exact for the sphere's first bounce)."""
    x = 1.0 - np.clip(data["mu"], 0.0, 1.0)
    m = np.clip(p["DIFFUSE_MIX"] + p["DIFFUSE_SLOPE"] * x, 0.0, 1.0)[..., None]
    g = np.clip(p["GLOSSY_2"] + p["GLOSSY_2_SLOPE"] * x, 0.0, 1.0)[..., None]
    glossy = (1.0 - g) * glossy_image(data, p["ROUGHNESS"])
    if np.any(g > 0.0):
        glossy = glossy + g * glossy_image(data, p["ROUGHNESS_2"])
    return m * data["diffuse"] + (1.0 - m) * glossy


def proxy_error(setups: dict, s: float, p: dict, floor: float = 0.0) -> float:
    """Mean over set-ups of the relative error of the blended proxy against FAST_LERP."""
    p = clipped(p, floor)
    return float(np.mean([
        metrics.relative_error(data[f"fl_{s:g}"], proxy_image(data, p), data["mask"])
        for data in setups.values()
    ]))  # fmt: skip


def minimise(setups, s, names, start: dict, floor: float = 0.0) -> tuple[dict, float]:
    """Nelder-Mead over the parameters ``names`` from ``start`` (the others held), the
    roughnesses at least ``floor``."""

    def cost(v):
        return proxy_error(setups, s, {**start, **dict(zip(names, v, strict=True))}, floor)

    x0 = [start[n] for n in names]
    result = scipy.optimize.minimize(
        cost, x0, method="Nelder-Mead",
        options={"xatol": 1e-3, "fatol": 1e-5, "maxfev": 400 * len(names),
                 "initial_simplex": [x0] + [
                     [v + (0.08 if i == j else 0.0) for j, v in enumerate(x0)]
                     for i in range(len(x0))]},
    )  # fmt: skip
    best = clipped({**start, **dict(zip(names, result.x, strict=True))}, floor)
    return best, proxy_error(setups, s, best)


def fit_knot(setups, s, previous: dict | None) -> dict:
    """The proxy at one interior knot: each stage of STAGES from the last kept one, every
    lobe's roughness at least roughness_floor(s)."""
    r0, floor = single_lobe.roughness(s), roughness_floor(s)
    kept = {"ROUGHNESS": r0, "DIFFUSE_MIX": single_lobe.diffuse_mix(s),
            "ROUGHNESS_2": min(1.0, 2.0 * r0 + 0.1), **UNUSED}  # fmt: skip
    kept_error = None
    errors, used = {}, []
    for stage, names in STAGES.items():
        starts = [kept]
        if stage == "second lobe":
            starts += [
                {**kept, "GLOSSY_2": 0.3, "ROUGHNESS_2": r2}
                for r2 in (0.5 * kept["ROUGHNESS"], min(1.0, 2.0 * kept["ROUGHNESS"] + 0.1))
            ]
        if previous is not None:
            starts.append({**kept, **{n: previous[n] for n in names}})
        starts = [clipped(start, floor) for start in starts]
        fits = [minimise(setups, s, names, start, floor) for start in starts]
        params, error = min(fits, key=lambda f: f[1])
        errors[stage] = error
        if kept_error is None or kept_error - error > TERM_GAIN:
            kept, kept_error = params, error
            used.append(stage)
    lobe_fit.ordered_lobes(kept, "second lobe" in used)
    return {"s": s, **kept, "terms": used, "fit_error": errors, "roughness_floor": floor}


def fit(setups, knots, log) -> list[dict]:
    table, previous = [], None
    for s in knots:
        if s == 0.0:
            entry = {"s": s, "ROUGHNESS": 1.0, "DIFFUSE_MIX": 1.0, "ROUGHNESS_2": 1.0, **UNUSED}
        elif s == 1.0:
            entry = {"s": s, "ROUGHNESS": 0.0, "DIFFUSE_MIX": 0.0, "ROUGHNESS_2": 0.0, **UNUSED}
        else:
            entry = previous = fit_knot(setups, s, previous)
            log(f"fit s={s:g}: " + ", ".join(f"{k} {v:.2%}" for k, v in entry["fit_error"].items())
                + f"; kept {', '.join(entry['terms'])}")  # fmt: skip
        table.append(entry)
    return table


def proxy_table(table) -> calibration.ProxyTable:
    return calibration.ProxyTable(
        [e["s"] for e in table], {name: [e[name] for e in table] for name in calibration.COLUMNS}
    )


def fast_lerp_proxy_material(tree, s: float):
    """A Fast Lerp node material whose Cycles side is ``tree`` (a proxy tree of nodes.py)."""
    mat = bpy_scene.material("Proxy", "fast_lerp", SPHERE_COLOR, s)
    bpy_scene.shader_node(mat).node_tree = tree
    return mat


def measure(fast_lerp, fast_lerp_variance, image_a, image_b, mask) -> tuple[float, float]:
    """(relative error of FAST_LERP against the mean of two Cycles renders, noise floor).

    E|a - b| / 2 = sqrt(2/pi) sigma of that mean gives Cycles' share of the noise floor."""
    proxy = 0.5 * (image_a + image_b)
    denominator = float(np.sum(mask[..., None] * np.abs(proxy)))
    cycles_floor = float(np.sum(mask[..., None] * np.abs(image_a - image_b))) / 2 / denominator
    kernel_floor = metrics.noise_floor(fast_lerp_variance, 0.0, proxy, mask)
    error = metrics.relative_error(fast_lerp, proxy, mask)
    return error, math.hypot(cycles_floor, kernel_floor)


def verify(table, setups, args, log, cluster=None) -> None:
    """Cycles renders, at every knot, the fitted proxy through the node tree nodes.py builds
    from it (what ships) and the single-lobe proxy of bench/single_lobe.py, each with two
    seeds of half the samples; their errors against FAST_LERP are stored beside the floor."""
    half = max(1, args.cycles_samples // 2)
    fitted = proxy_table(table)
    spec = ("table", fitted.knots, fitted.columns)
    tags, cached, requests = {}, {}, {}
    for entry in table:
        s = entry["s"]
        r, m = single_lobe.roughness(s), single_lobe.diffuse_mix(s)
        # At a knot the node tree's polylines give that knot's own values: they name it.
        knot = "_".join(f"{entry[c]:.4f}" for c in calibration.COLUMNS)
        tags[s] = {"new": (f"{s:g}_{knot}", spec), "old": (f"{r:.4f}_{m:.4f}", ("single", r, m))}
    for name in setups:
        path = cache_path(args, name, verify=True)
        cached[name] = dict(np.load(path)) if path and os.path.exists(path) else {}
        requests[name] = [
            ("proxy", f"{ab}_{tag}", s, proxy_spec, seed)
            for s, labels in tags.items()
            for tag, proxy_spec in labels.values()
            for ab, seed in (("a", 21), ("b", 22))
            if f"{ab}_{tag}" not in cached[name]
        ]
    settings = argparse.Namespace(**{**vars(args), "cycles_samples": half})
    for name, images in render_all(requests, settings, log, cluster).items():
        cached[name].update(images)
        path = cache_path(args, name, verify=True)
        if path:
            os.makedirs(args.cache, exist_ok=True)
            np.savez(path, **cached[name])
    for name, data in setups.items():
        for entry in table:
            s = entry["s"]
            for label, (tag, _) in tags[s].items():
                error, floor = measure(data[f"fl_{s:g}"], data[f"flvar_{s:g}"],
                                       cached[name][f"a_{tag}"], cached[name][f"b_{tag}"],
                                       data["mask"])  # fmt: skip
                entry.setdefault(f"error_{label}", {})[name] = error
                entry.setdefault(f"noise_floor_{label}", {})[name] = floor
            log(f"{name}: s={s:g} single lobe {entry['error_old'][name]:.2%}, "
                f"calibrated {entry['error_new'][name]:.2%}, "
                f"floor {entry['noise_floor_new'][name]:.2%}")  # fmt: skip
    for entry in table:
        for key in ("error_new", "error_old", "noise_floor_new", "noise_floor_old"):
            entry[f"mean_{key}"] = float(np.mean(list(entry[key].values())))


def _table_module(path, what, columns, table, residual, residual_doc) -> None:
    """Write the table module ``path``: SMOOTHNESS, every column of ``columns`` and RESIDUAL."""

    def row(name, key):
        values = "".join(f"    {e[key]:.4f},\n" for e in table)
        return f"{name} = (\n{values})\n"

    text = (
        f'"""{what}, written by bench/calibrate.py (do not edit).\n\nKnots of smoothness s '
        f"with the columns of addon/calibration.py at each, and\n{residual_doc}.\n"
        '"""\n\n'
        + row("SMOOTHNESS", "s")
        + "".join(row(c, c) for c in columns)
        + row("RESIDUAL", residual)
    )
    with open(path, "w") as f:
        f.write(text)


def write_table(
    table,
    residual: str = "mean_error_new",
    residual_doc: str = "the relative error the calibration measured there",
) -> None:
    """Rewrite addon/calibration_table.py (the GGX proxy EEVEE renders); RESIDUAL is each
    entry's ``residual`` (described in the module's docstring by ``residual_doc``)."""
    _table_module(TABLE_PATH, "The calibrated GGX proxy table of the Fast Lerp node (EEVEE's)",
                  calibration.COLUMNS, table, residual, residual_doc)  # fmt: skip


def write_cap_table(table) -> None:
    """Rewrite addon/calibration_cap_table.py (the cap proxy Cycles renders) and the table
    block of osl/fast_lerp.osl; RESIDUAL is the exactly sampled lobe distance. The shares
    are written to 4 decimals, the largest taking what makes them sum to 1 exactly."""
    table = [dict(e) for e in table]
    shares = [f"CAP_{i}_SHARE" for i in range(1, calibration.CAP_COUNT + 1)]
    for e in table:
        rounded = {k: round(e[k], 4) for k in shares}
        largest = max(shares, key=rounded.get)
        rounded[largest] = round(1.0 - sum(v for k, v in rounded.items() if k != largest), 4)
        e.update(rounded)
    _table_module(CAP_TABLE_PATH, "The calibrated cap proxy table of the Fast Lerp node "
                  "(Cycles' and OSL's)", calibration.CAP_COLUMNS, table, "lobe_distance_exact",
                  "the lobe distance of bench/cap_fit.py with the caps sampled exactly there "
                  "(bench/calibrate.py --caps)")  # fmt: skip

    def osl_row(key):
        return "{" + ", ".join(f"{e[key]:.4f}" for e in table) + "}"

    columns = ("s", *calibration.CAP_COLUMNS)
    block = f"#define FAST_LERP_KNOTS {len(table)}\n" + "".join(
        f"#define FAST_LERP_{'SMOOTHNESS' if c == 's' else c} {osl_row(c)}\n" for c in columns
    )
    with open(OSL_PATH) as f:
        osl = f.read()
    pattern = re.compile(
        r"(/\* BEGIN CALIBRATION TABLE[^\n]*\n)(.*?)(/\* END CALIBRATION TABLE)", re.S
    )
    if not pattern.search(osl):
        raise RuntimeError(f"{OSL_PATH} has no calibration table block")
    with open(OSL_PATH, "w") as f:
        f.write(pattern.sub(lambda m: m.group(1) + block + m.group(3), osl))


def caps(args, start: float, log) -> int:
    """--caps: the Cycles cap proxy fitted on the lobes (bench/cap_fit.py), its RESIDUAL the
    exactly sampled lobe distance at each knot (bench/proxy_accuracy.py verifies it on
    renders)."""
    start_entries = None
    if args.caps_start:
        with open(args.caps_start) as f:
            start_entries = json.load(f)["knots"]
    table = cap_fit.fit(args.knots, log, start=start_entries)
    if args.write:
        write_cap_table(table)
    return store_lobe_fit(args, table, start, "caps in lobe space (bench/cap_fit.py)", cap_fit,
                          CAP_RESULTS_PATH, [CAP_TABLE_PATH, OSL_PATH])  # fmt: skip


def store_lobe_fit(args, table, start: float, method: str, fitter, results_path: str,
                   written: list[str]) -> int:  # fmt: skip
    """Print the time of a lobe-space fit and store its knots as json (--json, or with
    --write ``results_path``), naming every file written."""
    elapsed = time.perf_counter() - start
    machine = f"{platform.machine()}, {os.cpu_count()} cores"
    print(f"{elapsed / 60:.1f} min on {machine}")
    path = args.json or (results_path if args.write else None)
    if path:
        with open(path, "w") as f:
            json.dump({"method": method, "minutes": elapsed / 60, "scales_cells": fitter.SCALES,
                       "incidences": fitter.INCIDENCES, "machine": machine, "knots": table},
                      f, indent=1)  # fmt: skip
        print(f"wrote {', '.join((written if args.write else []) + [path])}")
    return 0


def _knots(text: str) -> tuple[float, ...]:
    try:
        knots = tuple(float(k) for k in text.split(","))
        calibration.check_table(knots)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--knots {text}: {exc}") from None
    return knots


def _setups(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(","))
    unknown = [n for n in names if n not in SETUPS]
    if unknown:
        raise argparse.ArgumentTypeError(
            f"no set-up {unknown[0]!r}; the set-ups: {', '.join(SETUPS)}"
        )
    return names


def results(table, args, elapsed: float, from_cache: bool) -> dict:
    """What bench/results/calibration.json stores (``minutes`` the only timing)."""
    return {
        "size": args.size,
        "fast_lerp_samples": args.samples,
        "cycles_samples": args.cycles_samples,
        "bounces": BOUNCES,
        "setups": {name: SETUPS[name] for name in args.setups},
        "roughness_grid": ROUGHNESS_GRID,
        "term_gain": TERM_GAIN,
        "minutes": elapsed / 60,
        "renders_from_cache": from_cache,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "knots": table,
    }


def lobe_space(args, start: float, log) -> int:
    """--lobe-space: the table fitted on the lobes (bench/lobe_fit.py), its RESIDUAL the lobe
    distance at each knot; README's accuracy table holds its rendered verification
    (bench/proxy_accuracy.py)."""
    table = lobe_fit.fit(args.knots, log)
    if args.write:
        write_table(table, "lobe_distance_fit", "the lobe distance of bench/lobe_fit.py the fit "
                    "reached there (bench/calibrate.py --lobe-space)")  # fmt: skip
    return store_lobe_fit(args, table, start, "lobe space (bench/lobe_fit.py)", lobe_fit,
                          LOBE_RESULTS_PATH, [TABLE_PATH])  # fmt: skip


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--write", action="store_true", help="write the table into the add-on")
    parser.add_argument("--json", help="write the results (bench/results/calibration.json's "
                        "content) to this file")  # fmt: skip
    parser.add_argument("--cache", help="folder keeping the set-up renders between runs")
    parser.add_argument("--size", type=int, default=32, help="image side in pixels")
    parser.add_argument("--samples", type=int, default=6144, help="FAST_LERP samples per pixel")
    parser.add_argument("--cycles-samples", type=int, default=4096, help="Cycles samples")
    parser.add_argument("--knots", type=_knots, default=KNOTS,
                        help="smoothness knots, 0 to 1: 0,0.5,1 (default 0, 0.05, ..., 1)")  # fmt: skip
    parser.add_argument("--setups", type=_setups, default=tuple(SETUPS),
                        help=f"lighting set-ups, comma-separated (default all: {', '.join(SETUPS)})")  # fmt: skip
    parser.add_argument("--scheduler", help="render on a running Dask scheduler, tcp://HOST:8786")
    parser.add_argument("--workers", type=int, default=0, help="render on a local Dask cluster "
                        "of N workers (default: in this process)")  # fmt: skip
    parser.add_argument("--retries", type=int, default=2, help="resubmissions of a failed task")
    parser.add_argument("--fit-only", action="store_true", help="fit, print, verify nothing")
    parser.add_argument("--lobe-space", action="store_true", help="fit the lobes, not images "
                        "(bench/lobe_fit.py: no renders, no verification)")  # fmt: skip
    parser.add_argument("--caps", action="store_true", help="fit the Cycles cap proxy in lobe "
                        "space (bench/cap_fit.py)")  # fmt: skip
    parser.add_argument("--caps-start", help="with --caps: start from the knots of an earlier "
                        "run's calibration_caps.json (no differential evolution, only the chain)")  # fmt: skip
    args = parser.parse_args(argv)
    if args.size < 4 or args.samples < 1 or args.cycles_samples < 2:
        parser.error("--size must be at least 4, --samples at least 1, --cycles-samples at least 2")
    if args.workers < 0 or args.retries < 0:
        parser.error("--workers and --retries must be at least 0")
    start = time.perf_counter()

    log = elapsed_log(start)

    if args.caps:
        return caps(args, start, log)
    if args.lobe_space:
        return lobe_space(args, start, log)
    addon.register()
    with farm(args, log) as cluster:
        setups, from_cache = render_setups(args, log, cluster)
        table = fit(setups, args.knots, log)
        if args.fit_only:
            return 0
        verify(table, setups, args, log, cluster)
        # A knot keeps its incidence terms and second lobe only where the verified renders
        # (not the blended images) show them lowering the mean error by TERM_GAIN; elsewhere
        # it falls back to the single-lobe proxy, and the fallback is verified in turn.
        fallback = [e for e in table if 0.0 < e["s"] < 1.0
                    and e["mean_error_new"] > e["mean_error_old"] - TERM_GAIN]  # fmt: skip
        for e in fallback:
            r, m = single_lobe.roughness(e["s"]), single_lobe.diffuse_mix(e["s"])
            e.update(ROUGHNESS=r, DIFFUSE_MIX=m, ROUGHNESS_2=r, **UNUSED)
            e["terms"] = ["single lobe (verified renders)"]
            log(f"s={e['s']:g}: the verified renders keep the single-lobe proxy")
        if fallback:
            verify(table, setups, args, log, cluster)
    names = " ".join(f"{n[:12]:>12}" for n in args.setups)
    print("\nrelative error, single-lobe proxy / calibrated proxy / noise floor, per set-up")
    print(f"{'s':>5} {names} {'mean':>17} {'floor':>6}  terms kept")
    for e in table:
        cells = " ".join(f"{e['error_old'][n]:5.1%}/{e['error_new'][n]:5.1%}" for n in args.setups)
        print(f"{e['s']:5.2f} {cells} {e['mean_error_old']:8.2%}/{e['mean_error_new']:7.2%} "
              f"{e['mean_noise_floor_new']:6.2%}  {', '.join(e.get('terms', []))}")  # fmt: skip
    elapsed = time.perf_counter() - start
    print(f"\n{elapsed / 60:.1f} min on {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Blender {bpy.app.version_string}")  # fmt: skip
    paths = [args.json] if args.json else []
    if args.write:
        write_table(table)
        paths.append(RESULTS_PATH)
    for path in paths:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(path, "w") as f:
            json.dump(results(table, args, elapsed, from_cache), f, indent=1)
    if paths:
        print(f"wrote {', '.join(([TABLE_PATH] if args.write else []) + paths)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
