"""Fit the Cycles proxy of the Fast Lerp node, a diffuse lobe and a few toon caps, in lobe
space (no renders): addon/calibration.CapTable's form.

Why caps. At normal incidence the lerp lobe is a mixture of uniform caps: with the mirror
direction r = n, d = normalize((1 - a) r + a c) moves off r by about a / (1 - a) times
the cosine sample's tangential part, which is uniform on the unit disk (Malley), so one a
gives a uniform cap and the law of a a nested family of them, with a spike at r. Its
support is compact. Every microfacet lobe has long tails, so no mix of GGX lobes follows
it: in a one-off check (linear programming, any weights, each incidence alone, 6 and 12
degree cells) the best mix of bench/lobe_fit.py's GGX grid, bent normals included, stayed
0.06-0.37 away at s = 0.3-0.7, the best mix of uniform caps 0.002-0.115 (README,
Calibration). Cycles' Glossy Toon BSDF is
such a cap: f cos = intensity(angle to the reflection of Incoming about its normal) / (2 pi
(1 - cos A)), intensity 1 within Size * 90 degrees, falling linearly to 0 over a further
Smooth * 90 degrees, A their sum, nothing below its normal or the geometric surface
(intern/cycles/kernel/closure/bsdf_toon.h). Each cap here has an outer angle A = SIZE *
90 degrees, the last RAMP of it the linear fall, a normal bent toward the viewer as the
glossy lobes of bench/lobe_fit.py, and its colour scaled by ``calibration.cap_gain`` so
that its albedo above its own horizon is 1.

The distance is bench/lobe_fit's L1 of the two lobes' masses, here the mean over cells of
about 3, 6 and 12 degrees (SCALES), each incidence weighted by its share of a sphere's
pixels. The fit blends
precomputed cap masses on a grid of (bend, size, ramp); ``exact_distance`` re-samples the
fitted caps themselves, which the table reports beside the fit's own figure.
"""

from __future__ import annotations

import itertools
import math
import multiprocessing
import os

import numpy as np
import scipy.optimize
from fastlerp_kernel import sampling

from addon import calibration
from bench import lobe_distance, lobe_fit, single_lobe

CAPS = calibration.CAP_COUNT
SIZES = tuple(np.round(np.concatenate([np.geomspace(calibration.CAP_MIN_SIZE, 0.1, 12),
                                        np.linspace(0.12, 1.0, 19)]), 5))  # fmt: skip
RAMPS = (0.0, 0.5, 1.0)
# Bend fractions alpha / theta of the grid: steps of 0.0125 up to 0.1 (a sharp cap's bend,
# where a step of 0.05 moved its centre 6 degrees at 60 degrees and the blend of two grid
# caps was a double lobe), then 0.025 up to 0.2 and lobe_fit's 0.05 up to 0.5.
FRACTIONS = np.round(np.concatenate([np.arange(0.0, 0.1, 0.0125), np.arange(0.1, 0.2, 0.025),
                                     np.arange(0.2, 0.5001, 0.05)]), 4)  # fmt: skip
SCALES = (1, 2, 4)  # cells summed per side: about 3, 6 and 12 degrees
INCIDENCES = lobe_fit.INCIDENCES
# Per cap: (SIZE, SIZE_SLOPE, BEND, BEND_SLOPE, RAMP); before them DIFFUSE_MIX, DIFFUSE_SLOPE
# and CAPS share weights (normalised to sum 1).
CAP_BOUNDS = ((SIZES[0], 1.0), (-1.0, 1.0), (0.0, 1.0), (-1.0, 1.0), (0.0, 1.0))
HEAD_BOUNDS = ((0.0, 1.0), (-1.0, 1.0))
SHARE_BOUND = (0.0, 4.0)


def features(m: np.ndarray) -> np.ndarray:
    """Masses summed over the cells of every scale of SCALES, side by side, divided by their
    number: the L1 of two feature vectors is bench/lobe_fit's distance."""
    parts = [lobe_fit.coarse(m, k).reshape(*m.shape[:-2], -1) for k in SCALES]
    return np.concatenate(parts, axis=-1) / len(SCALES)


def cap_directions(theta: float, bend_fraction: float, size: float, ramp: float, count: int, rng):
    """Directions and weights of one cap at incidence theta (degrees): normal tilted toward
    the viewer by bend_fraction * theta, Cycles' toon lobe about it with outer angle
    size * 90 degrees and its last ``ramp`` falling linearly, weights summing to 1 over the
    whole cap, zero below the cap's normal or the geometric surface (as Cycles drops them)."""
    t = math.radians(theta)
    a = bend_fraction * t
    normal = np.array([math.sin(a), 0.0, math.cos(a)])
    wo = lobe_distance.outgoing(theta)
    r = 2.0 * normal.dot(wo) * normal - wo
    outer = size * math.pi / 2.0
    cos_t = 1.0 - rng.random(count) * (1.0 - math.cos(outer))
    sin_t = np.sqrt(np.maximum(1.0 - cos_t * cos_t, 0.0))
    phi = 2.0 * math.pi * rng.random(count)
    t1 = np.cross(r, [0.0, 1.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(r, t1)
    dirs = ((sin_t * np.cos(phi))[:, None] * t1 + (sin_t * np.sin(phi))[:, None] * t2
            + cos_t[:, None] * r)  # fmt: skip
    angle = np.arccos(np.clip(cos_t, -1.0, 1.0))
    inner = outer * (1.0 - ramp)
    fall = max(outer - inner, 1e-12)
    intensity = np.where(angle < inner, 1.0, np.clip(1.0 - (angle - inner) / fall, 0.0, 1.0))
    weights = intensity / intensity.sum()
    return dirs, np.where((dirs[:, 2] > 0.0) & (dirs @ normal > 0.0), weights, 0.0)


def cap_features(theta, bend_fraction, size, ramp, count, rng) -> np.ndarray:
    dirs, weights = cap_directions(theta, bend_fraction, size, ramp, count, rng)
    return features(lobe_fit.masses(dirs, weights))


def _cell(grid, x):
    """(j, t) per element: x lies a fraction t from grid[j] to grid[j + 1] (clamped)."""
    grid = np.asarray(grid)
    x = np.clip(x, grid[0], grid[-1])
    j = np.clip(np.searchsorted(grid, x, side="right") - 1, 0, len(grid) - 2)
    return j, (x - grid[j]) / (grid[j + 1] - grid[j])


class CapLobes:
    """Features of the lerp lobe, the cosine lobe and a grid of caps at every incidence."""

    def __init__(self, knots, count: int = 60_000, lerp_count: int = 1_500_000, seed: int = 1):
        rng = np.random.default_rng(seed)
        self.theta = np.radians(INCIDENCES)
        self.x = 1.0 - np.cos(self.theta)
        self.weights = lobe_fit.incidence_weights(INCIDENCES)
        cos = lobe_distance.cosine_samples(4 * count, rng)
        self.diffuse = features(lobe_fit.masses(cos, np.full(len(cos), 1.0 / len(cos))))
        self.lerp = {}
        for s in knots:
            rows = []
            for theta in INCIDENCES:
                dirs = sampling.sample_lerp(lobe_distance.outgoing(theta), s, lerp_count, seed + 3)
                m = lobe_fit.masses(dirs.astype(np.float64), np.full(len(dirs), 1.0 / len(dirs)))
                rows.append(features(m))
            self.lerp[s] = np.array(rows)
        shape = (len(INCIDENCES), len(FRACTIONS), len(SIZES), len(RAMPS), self.diffuse.shape[-1])
        self.grid = np.zeros(shape, dtype=np.float32)
        for i, theta in enumerate(INCIDENCES):
            for f, fraction in enumerate(FRACTIONS):
                for j, size in enumerate(SIZES):
                    for g, ramp in enumerate(RAMPS):
                        if theta == 0.0 and f > 0:  # no bend at normal incidence
                            self.grid[i, f, j, g] = self.grid[i, 0, j, g]
                        else:
                            self.grid[i, f, j, g] = cap_features(theta, fraction, size, ramp,
                                                                 count, rng)  # fmt: skip
        self._rows = np.arange(len(INCIDENCES))

    def cap(self, size, bend, ramp: float) -> np.ndarray:
        """Features of one cap at every incidence: outer size and bend per incidence,
        blended linearly between the grid's bend fractions, sizes and ramps."""
        fraction = lobe_fit.bend_fraction(bend, self.theta)
        q, u = _cell(FRACTIONS, fraction)
        j, t = _cell(SIZES, size)
        g, v = _cell(RAMPS, np.full(len(INCIDENCES), ramp))
        out = 0.0
        for dq, wq in ((0, 1.0 - u), (1, u)):
            for dj, wj in ((0, 1.0 - t), (1, t)):
                for dg, wg in ((0, 1.0 - v), (1, v)):
                    corner = self.grid[self._rows, q + dq, j + dj, g + dg]
                    out = out + (wq * wj * wg)[:, None] * corner
        return out

    def proxy(self, p: dict) -> np.ndarray:
        """Features of the proxy with the columns ``p`` (calibration.CapTable's names)."""
        m = calibration.clamp_line(p["DIFFUSE_MIX"], p["DIFFUSE_SLOPE"], self.x)
        caps = 0.0
        for i in range(1, CAPS + 1):
            size = np.clip(p[f"CAP_{i}_SIZE"] + p[f"CAP_{i}_SIZE_SLOPE"] * self.x, SIZES[0], 1.0)
            bend = calibration.clamp_line(p[f"CAP_{i}_BEND"], p[f"CAP_{i}_BEND_SLOPE"], self.x)
            caps = caps + p[f"CAP_{i}_SHARE"] * self.cap(size, bend, p[f"CAP_{i}_RAMP"])
        return m[:, None] * self.diffuse + (1.0 - m)[:, None] * caps

    def per_incidence(self, s: float, p: dict) -> np.ndarray:
        return np.abs(self.lerp[s] - self.proxy(p)).sum(axis=-1)

    def distance(self, s: float, p: dict) -> float:
        return float(self.weights @ self.per_incidence(s, p))


def columns_of(v, by_size: bool = True) -> dict:
    """The CapTable columns of an optimiser vector: shares normalised, the caps in the
    vector's order or (by_size) largest first."""
    v = np.asarray(v, dtype=np.float64)
    shares = np.abs(v[2 : CAPS + 2])
    shares = shares / shares.sum() if shares.sum() > 0.0 else np.full(CAPS, 1.0 / CAPS)
    p = {"DIFFUSE_MIX": float(np.clip(v[0], 0, 1)), "DIFFUSE_SLOPE": float(np.clip(v[1], -1, 1)),
         "MIRROR": 0.0}  # fmt: skip
    caps = []
    for i in range(CAPS):
        values = v[CAPS + 2 + 5 * i : CAPS + 7 + 5 * i]
        caps.append([shares[i]] + [float(np.clip(x, lo, hi))
                                   for x, (lo, hi) in zip(values, CAP_BOUNDS, strict=True)])  # fmt: skip
    if by_size:
        caps.sort(key=lambda c: -c[1])
    for i, (share, size, size_slope, bend, bend_slope, ramp) in enumerate(caps, 1):
        p.update({f"CAP_{i}_SHARE": float(share), f"CAP_{i}_SIZE": size,
                  f"CAP_{i}_SIZE_SLOPE": size_slope, f"CAP_{i}_BEND": bend,
                  f"CAP_{i}_BEND_SLOPE": bend_slope, f"CAP_{i}_RAMP": ramp})  # fmt: skip
    return p


CAP_KEYS = ("SHARE", "SIZE", "SIZE_SLOPE", "BEND", "BEND_SLOPE", "RAMP")


def vector_of(p: dict, order=None) -> np.ndarray:
    """The optimiser vector of the columns ``p``, its caps in ``order`` (1-based; default
    1..CAPS)."""
    order = order or range(1, CAPS + 1)
    head = [p["DIFFUSE_MIX"], p["DIFFUSE_SLOPE"]] + [p[f"CAP_{i}_SHARE"] for i in order]
    caps = [p[f"CAP_{i}_{k}"] for i in order for k in CAP_KEYS[1:]]
    return np.array(head + caps)


def matched_order(p: dict, reference: dict) -> tuple[int, ...]:
    """The order of p's caps nearest, cap by cap, to reference's (share, size and bend)."""

    def gap(i, j):
        return sum(abs(p[f"CAP_{i}_{k}"] - reference[f"CAP_{j}_{k}"])
                   for k in ("SHARE", "SIZE", "BEND"))  # fmt: skip

    return min(itertools.permutations(range(1, CAPS + 1)),
               key=lambda order: sum(gap(i, j) for j, i in enumerate(order, 1)))  # fmt: skip


def mean_columns(a: dict, b: dict) -> dict:
    """The columns half way between two knots, as piecewise-linear interpolation gives them."""
    return {name: 0.5 * (a[name] + b[name]) for name in calibration.CAP_COLUMNS}


BOUNDS = list(HEAD_BOUNDS) + [SHARE_BOUND] * CAPS + list(CAP_BOUNDS) * CAPS

DISTANCE_PATH = os.path.join(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
    "bench",
    "results",
    "lobe_distance_caps.json",
)
CHAIN_EVALUATIONS = 2500  # Nelder-Mead evaluations per start in ``chain``
_LOBES: CapLobes | None = None  # the grid a forked worker reads (fit)


def fit_knot(s: float, lobes: CapLobes | None = None, seed: int = 1) -> dict:
    """The proxy at one interior knot: differential evolution over BOUNDS, then Nelder-Mead."""
    lobes = lobes or _LOBES

    def cost(v):
        return lobes.distance(s, columns_of(v))

    result = scipy.optimize.differential_evolution(cost, BOUNDS, seed=seed, tol=1e-6,
                                                   maxiter=300, popsize=10, polish=False)  # fmt: skip
    result = scipy.optimize.minimize(cost, result.x, method="Nelder-Mead",
                                     options={"maxfev": 6000, "xatol": 1e-5, "fatol": 1e-7})  # fmt: skip
    p = columns_of(result.x)
    return {"s": s, **p, "lobe_distance_fit": lobes.distance(s, p),
            "lobe_distance_per_incidence": lobes.per_incidence(s, p).tolist()}  # fmt: skip


def cap_masses(p: dict, theta: float, count: int, rng) -> np.ndarray:
    """Masses of the caps of the proxy ``p`` at incidence theta (degrees), each sampled at its
    own size, ramp and bend (no grid), weighted by its share of the glossy part."""
    t = math.radians(theta)
    x = 1.0 - math.cos(t)
    out = 0.0
    for i in range(1, CAPS + 1):
        size = min(max(p[f"CAP_{i}_SIZE"] + p[f"CAP_{i}_SIZE_SLOPE"] * x, SIZES[0]), 1.0)
        k = float(calibration.clamp_line(p[f"CAP_{i}_BEND"], p[f"CAP_{i}_BEND_SLOPE"], x))
        fraction = float(lobe_fit.bend_fraction(k, t))
        dirs, w = cap_directions(theta, fraction, size, p[f"CAP_{i}_RAMP"], count, rng)
        out = out + p[f"CAP_{i}_SHARE"] * lobe_fit.masses(dirs, w)
    return out


def ggx_masses(table: calibration.ProxyTable, s: float, theta: float, count: int, seed: int):
    """Masses of the glossy part of the GGX proxy ``table`` at (s, theta), its lobes sampled at
    their own roughness and bend (bench/lobe_fit.bent_ggx_masses)."""
    t = math.radians(theta)
    mu = math.cos(t)
    g = table.second_share(s, mu)
    out = 0.0
    for lobe, key, weight in ((1, "ROUGHNESS", 1.0 - g), (2, "ROUGHNESS_2", g)):
        if weight <= 0.0:
            continue
        k = table.bend(s, mu, lobe)
        fraction = float(lobe_fit.bend_fraction(k, t))
        r = max(table.value(key, s), 0.02)
        out = out + weight * lobe_fit.bent_ggx_masses(theta, fraction, r, count, seed + lobe)
    return out


def exact_distance(s: float, p: dict, count: int = 400_000, seed: int = 9,
                   incidences=INCIDENCES, proxy: str = "caps"):  # fmt: skip
    """(weighted, per incidence) distance of the lerp lobe from a proxy with every lobe sampled
    at its own parameters (no grid blending): the caps ``p`` (proxy "caps"), or at s the
    shipped GGX table ("ggx") or the single-lobe proxy ("single lobe", the same with one
    unbent lobe)."""
    rng = np.random.default_rng(seed)
    cos = lobe_distance.cosine_samples(count, rng)
    diffuse = lobe_fit.masses(cos, np.full(count, 1.0 / count))
    if proxy == "single lobe":
        r = single_lobe.roughness(s)
        table = calibration.ProxyTable((0.0, 1.0), {
            **{name: (0.0, 0.0) for name in calibration.COLUMNS},
            "ROUGHNESS": (r, r), "ROUGHNESS_2": (r, r),
            "DIFFUSE_MIX": (single_lobe.diffuse_mix(s),) * 2})  # fmt: skip
    else:
        table = calibration.TABLE
    per = []
    for theta in incidences:
        x = 1.0 - math.cos(math.radians(theta))
        wo = lobe_distance.outgoing(theta)
        lerp_dirs = sampling.sample_lerp(wo, s, 4 * count, seed + 1).astype(np.float64)
        lerp = lobe_fit.masses(lerp_dirs, np.full(len(lerp_dirs), 1.0 / len(lerp_dirs)))
        if proxy == "caps":
            m = float(calibration.clamp_line(p["DIFFUSE_MIX"], p["DIFFUSE_SLOPE"], x))
            glossy = cap_masses(p, theta, count, rng)
        else:
            m = table.diffuse_weight(s, 1.0 - x)
            glossy = ggx_masses(table, s, theta, count, seed + 17)
        diff = lerp - m * diffuse - (1.0 - m) * glossy
        per.append(float(np.mean([np.abs(lobe_fit.coarse(diff, k)).sum() for k in SCALES])))
    per = np.array(per)
    return float(lobe_fit.incidence_weights(incidences) @ per), per.tolist()


def end_knot(s: float, neighbour: dict) -> dict:
    """s = 0 (the Diffuse BSDF) and s = 1 (a mirror): exact; the caps keep the neighbour's
    values, weighted 0, so that the columns interpolate toward them."""
    p = {k: neighbour[k] for k in calibration.CAP_COLUMNS}
    p.update(DIFFUSE_MIX=1.0 if s == 0.0 else 0.0, DIFFUSE_SLOPE=0.0,
             MIRROR=1.0 if s == 1.0 else 0.0)  # fmt: skip
    return {"s": s, **p, "lobe_distance_fit": 0.0, "lobe_distance_exact": 0.0}


def chain(entries: list[dict], lobes: CapLobes, log) -> list[dict]:
    """The fits made continuous in s: from the second knot up, each knot is polished by
    Nelder-Mead on its distance plus the distance half way to the knot below (where the
    table interpolates the two), its caps kept in the order of the knot below; from two
    starts, the knot below's columns and its own fit matched to them, the lower kept."""
    first = {k: entries[0][k] for k in ("s", *calibration.CAP_COLUMNS)}
    out = [{**first, "lobe_distance_fit": lobes.distance(first["s"], first),
            "lobe_distance_per_incidence": lobes.per_incidence(first["s"], first).tolist()}]  # fmt: skip
    for entry in entries[1:]:
        below, s = out[-1], entry["s"]
        middle = round(0.5 * (below["s"] + s), 6)

        def cost(v, below=below, s=s, middle=middle):
            p = columns_of(v, by_size=False)
            return lobes.distance(s, p) + lobes.distance(middle, mean_columns(below, p))

        best = None
        for start in (vector_of(below), vector_of(entry, matched_order(entry, below))):
            result = scipy.optimize.minimize(cost, start, method="Nelder-Mead",
                                             options={"maxfev": CHAIN_EVALUATIONS,
                                                      "xatol": 1e-5, "fatol": 1e-7})  # fmt: skip
            if best is None or result.fun < best.fun:
                best = result
        p = columns_of(best.x, by_size=False)
        out.append({"s": s, **p, "lobe_distance_fit": lobes.distance(s, p),
                    "lobe_distance_per_incidence": lobes.per_incidence(s, p).tolist(),
                    "lobe_distance_half_way_below": lobes.distance(middle, mean_columns(below, p))})  # fmt: skip
        log(f"cap chain s={s:g}: distance {out[-1]['lobe_distance_fit']:.3f}, half way below "
            f"{out[-1]['lobe_distance_half_way_below']:.3f}")  # fmt: skip
    return out


def fit(knots, log, processes: int = 2, start: list[dict] | None = None, **lobe_args) -> list[dict]:
    """Table entries (bench/calibrate.py's form) at every knot: the interior ones fitted in
    ``processes`` forked workers that share one grid (or taken from ``start``, an earlier
    fit's entries), then chained (``chain``)."""
    global _LOBES
    interior = [s for s in knots if 0.0 < s < 1.0]
    middles = [round(0.5 * (a + b), 6) for a, b in zip(interior, interior[1:], strict=False)]
    _LOBES = CapLobes(interior + middles, **lobe_args)
    log(f"cap grid: {_LOBES.grid.shape[0] * _LOBES.grid[0].size // _LOBES.grid.shape[-1]} caps")
    if start is None:
        with multiprocessing.get_context("fork").Pool(processes) as pool:
            entries = pool.map(fit_knot, interior)
    else:
        by_s = {e["s"]: e for e in start}
        entries = [{"s": s, **{k: by_s[s][k] for k in calibration.CAP_COLUMNS}} for s in interior]
    entries = chain(entries, _LOBES, log)
    for entry in entries:
        s = entry["s"]
        entry["lobe_distance_exact"], entry["lobe_distance_per_incidence_exact"] = exact_distance(
            s, entry
        )
        log(f"cap fit s={s:g}: distance {entry['lobe_distance_fit']:.3f} (grid), "
            f"{entry['lobe_distance_exact']:.3f} (exact caps)")  # fmt: skip
    by_s = {e["s"]: e for e in entries}
    table = []
    for s in knots:
        if s in by_s:
            table.append(by_s[s])
        else:
            table.append(end_knot(s, entries[0] if s == 0.0 else entries[-1]))
    return table


def main(argv=None) -> int:
    """Print (and with --write store) the lobe distance per s and incidence of the single-lobe
    proxy, the bent GGX proxy (EEVEE's) and the cap proxy (Cycles'), every lobe sampled at
    its own parameters, at the s of every sphere bench/proxy_accuracy.py renders."""
    import argparse
    import json
    import platform
    import time

    parser = argparse.ArgumentParser(description=main.__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=200_000, help="samples per lobe")
    parser.add_argument("--write", action="store_true", help="store " + DISTANCE_PATH)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    incidences = lobe_distance.INCIDENCES
    rows = []
    print(f"lobe distance (cells of about 3, 6 and 12 degrees) at incidences {incidences}")
    from bench import proxy_accuracy  # imports bpy
    from bench.scenes import standard_scene

    spheres = {s for s, _ in standard_scene.MATERIALS.values() if 0.0 < s < 1.0}
    for s in sorted(spheres | set(proxy_accuracy.UNSEEN_SMOOTHNESS)):  # the rendered spheres
        p = {name: calibration.CAP_TABLE.value(name, s) for name in calibration.CAP_COLUMNS}
        row = {"s": s}
        for proxy in ("single lobe", "ggx", "caps"):
            total, per = exact_distance(s, p, args.count, incidences=incidences, proxy=proxy)
            row[proxy] = {"weighted": total, "per_incidence": per}
            print(f"s={s:4.2f} {proxy:>11}: {total:.3f}  " + " ".join(f"{d:.3f}" for d in per))
        rows.append(row)
    elapsed = time.perf_counter() - start
    machine = f"{platform.machine()}, {os.cpu_count()} cores"
    print(f"{elapsed / 60:.1f} min on {machine}")
    if args.write:
        with open(DISTANCE_PATH, "w") as f:
            json.dump({"incidences_degrees": incidences, "scales_cells": SCALES,
                       "samples_per_lobe": args.count, "machine": machine,
                       "minutes": elapsed / 60, "table": calibration.VERSION, "rows": rows},
                      f, indent=1)  # fmt: skip
        print(f"wrote {DISTANCE_PATH}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
