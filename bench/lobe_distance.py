"""How far the Cycles proxy's lobe lies from the lerp lobe, per smoothness s and incidence.

The lobe is f cos(theta_i) over the hemisphere for one outgoing direction at
incidence theta_o (colour 1). The lerp lobe is the kernel's implied density
``lerp_pdf`` (the lerp sampler's weight is exactly 1, so f cos = pdf). The proxy's
lobe is its diffuse term cos / pi plus its Multiscatter GGX terms, each the kernel's
single-scattering GGX ``ggx_eval`` divided by its directional albedo E(theta_o):
for a white Glossy BSDF Cycles' Multiscatter GGX is the single-scattering lobe
with the energy lost below the horizon put back (albedo scaling, Turquin 2019,
which Cycles 4+ uses), so this is exact in the total and approximate in the
shape of the returned energy. The distance is L1,

    D = integral |f_lerp cos - f_proxy cos| dw   in [0, 2] (0: the same lobe),

estimated by multi-sample importance sampling with half the samples from each lobe's
own sampler (balance heuristic): the integrand |f - g| / mean pdf is bounded, so
the estimate's noise is below 0.01 at the default count. s = 0 and s = 1 have
exact proxies (0 by construction) and are not integrated.

    .venv/bin/python -m bench.lobe_distance [--count N] [--every K] [--write]

--write stores bench/results/lobe_distance.json (both proxies, every knot). --bound also
fits, at a few s, the best diffuse + two-GGX mixture at each incidence on its own: the
distance no isotropic proxy of these lobes can beat.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time

import numpy as np
import scipy.optimize
from fastlerp_kernel import sampling

from addon import calibration
from bench import single_lobe

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESULTS_PATH = os.path.join(ROOT, "bench", "results", "lobe_distance.json")
INCIDENCES = (0.0, 30.0, 60.0, 75.0, 85.0)


def outgoing(theta_degrees: float) -> np.ndarray:
    t = math.radians(theta_degrees)
    return np.array([math.sin(t), 0.0, math.cos(t)])


def cosine_samples(count: int, rng) -> np.ndarray:
    u1, u2 = rng.random(count), rng.random(count)
    r, phi = np.sqrt(u1), 2.0 * math.pi * u2
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(1.0 - u1, 0.0))], 1)


def ggx_albedo(wo, alpha: float, count: int, seed: int) -> float:
    """Directional albedo E(wo) of single-scattering GGX (mean sample weight)."""
    _, weights = sampling.sample_ggx(wo, alpha, count, seed)
    return float(np.mean(weights))


class ProxyLobe:
    """sum_k w_k lobe_k with lobes ('diffuse', None) or ('ggx', roughness): f cos, pdf, samples."""

    def __init__(self, terms, wo, count, seed):
        self.wo = wo
        self.terms = [(w, kind, r) for w, kind, r in terms if w > 0.0]
        total = sum(w for w, _, _ in self.terms)
        self.terms = [(w / total if total > 1.0 else w, k, r) for w, k, r in self.terms]
        self.albedo = {}
        for _, kind, r in self.terms:
            if kind == "ggx" and r * r > 1e-7:
                self.albedo[r] = ggx_albedo(wo, r * r, count, seed + 7)
        self.mirror = [w for w, kind, r in self.terms if kind == "ggx" and r * r <= 1e-7]

    def f_cos(self, dirs):
        value = np.zeros(len(dirs))
        for w, kind, r in self.terms:
            if kind == "diffuse":
                value += w * np.maximum(dirs[:, 2], 0.0) / math.pi
            elif r in self.albedo:
                value += w * sampling.ggx_eval(self.wo, r * r, dirs) / self.albedo[r]
        return value

    def pdf(self, dirs):
        weight = sum(w for w, _, r in self.terms if r is None or r in self.albedo)
        value = np.zeros(len(dirs))
        for w, kind, r in self.terms:
            if kind == "diffuse":
                value += w * np.maximum(dirs[:, 2], 0.0) / math.pi
            elif r in self.albedo:
                value += w * sampling.ggx_pdf(self.wo, r * r, dirs)
        return value / weight if weight > 0 else value

    def sample(self, count, seed, rng):
        weights = np.array([w for w, _, r in self.terms if r is None or r in self.albedo])
        if len(weights) == 0:
            return np.zeros((0, 3))
        counts = rng.multinomial(count, weights / weights.sum())
        smooth = [(k, r) for _, k, r in self.terms if r is None or r in self.albedo]
        parts = []
        for n, (kind, r) in zip(counts, smooth, strict=True):
            if n == 0:
                continue
            if kind == "diffuse":
                parts.append(cosine_samples(n, rng))
            else:
                dirs, weights_k = sampling.sample_ggx(self.wo, r * r, n, seed + len(parts))
                parts.append(dirs[weights_k > 0])
        return np.concatenate(parts).astype(np.float64)


def l1_distance(s: float, theta: float, terms, count: int, seed: int = 1) -> float:
    """L1 distance between the lerp lobe and the proxy lobe ``terms`` at (s, theta_o)."""
    wo = outgoing(theta)
    rng = np.random.default_rng(seed)
    proxy = ProxyLobe(terms, wo, count, seed)
    lerp_dirs = sampling.sample_lerp(wo, s, count, seed).astype(np.float64)
    proxy_dirs = proxy.sample(count, seed + 3, rng)
    dirs = np.concatenate([lerp_dirs, proxy_dirs])
    dirs = dirs[dirs[:, 2] > 0.0]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    f = sampling.lerp_pdf(wo, s, dirs).astype(np.float64)
    g = proxy.f_cos(dirs)
    n_l, n_p = count, len(proxy_dirs)
    p = (n_l * f + n_p * proxy.pdf(dirs)) / (n_l + n_p)
    keep = p > 0
    smooth = float(np.sum(np.abs(f - g)[keep] / p[keep]) / (n_l + n_p))
    # A mirror term is a Dirac lobe the lerp lobe (smooth for s < 1) never matches.
    return smooth + sum(proxy.mirror)


def nearest_ggx_roughness(s: float, theta: float, count: int = 20_000, seed: int = 1) -> float:
    """The roughness of the one GGX lobe (unit albedo) nearest the lerp lobe at (s, theta_o)
    in L1 (bounded scalar search over 0.02-1, the same random numbers at every roughness)."""
    result = scipy.optimize.minimize_scalar(
        lambda r: l1_distance(s, theta, [(1.0, "ggx", r)], count, seed),
        bounds=(0.02, 1.0), method="bounded", options={"xatol": 0.005},
    )  # fmt: skip
    return float(result.x)


HISTOGRAM_SIDE = 24  # square cells of 2 pi / 576 = 0.011 sr, about 6 degrees


def _bin_masses(dirs, weights, side: int = HISTOGRAM_SIDE) -> np.ndarray:
    """Masses over side^2 cells of equal solid angle with no pole: the hemisphere
    onto the unit disk by Lambert's equal-area projection, the disk onto the square by the
    inverse of Shirley and Chiu's concentric map (1997), a square grid there."""
    z = np.clip(dirs[:, 2], 0.0, 1.0)
    x, y = dirs[:, 0] / np.sqrt(1.0 + z), dirs[:, 1] / np.sqrt(1.0 + z)
    r, phi = np.hypot(x, y), np.arctan2(y, x)
    quarter = np.round(phi / (math.pi / 2)).astype(int) % 4
    local = phi - quarter * (math.pi / 2)
    local = (local + math.pi) % (2 * math.pi) - math.pi
    a, b = r, r * local * 4.0 / math.pi
    u = np.select([quarter == 0, quarter == 1, quarter == 2], [a, -b, -a], b)
    v = np.select([quarter == 0, quarter == 1, quarter == 2], [b, a, -b], -a)
    n = side
    iu = np.clip(((u + 1.0) / 2.0 * n).astype(int), 0, n - 1)
    iv = np.clip(((v + 1.0) / 2.0 * n).astype(int), 0, n - 1)
    return np.bincount(iu * n + iv, weights=weights, minlength=n * n)


def histogram_distance(s: float, theta: float, terms, count: int, seed: int = 1) -> float:
    """L1 distance of the two lobes' masses over equal-solid-angle cells of about 6 degrees,
    each lobe from its own sampler (``count`` samples a lobe): a mirror term and the lerp
    lobe's sharp spike at the mirror direction fall in one bin, as they do for a light of a
    few degrees. Noise adds about 0.02 at 400 000 samples."""
    wo = outgoing(theta)
    rng = np.random.default_rng(seed)
    lerp = sampling.sample_lerp(wo, s, count, seed).astype(np.float64)
    masses = _bin_masses(lerp, np.full(len(lerp), 1.0 / count))
    mirror = np.array([[-wo[0], -wo[1], wo[2]]])
    for k, (w, kind, r) in enumerate(t for t in terms if t[0] > 0.0):
        if kind == "diffuse":
            dirs, weights = cosine_samples(count, rng), np.full(count, 1.0)
        elif r * r <= 1e-7:
            dirs, weights = mirror, np.ones(1)
        else:
            dirs, weights = sampling.sample_ggx(wo, r * r, count, seed + 5 + k)
            dirs, weights = dirs.astype(np.float64), weights.astype(np.float64)
        # Each term with albedo 1 (Multiscatter GGX keeps the energy single scattering loses).
        masses -= _bin_masses(dirs, w * weights / weights.sum())
    return float(np.abs(masses).sum())


def best_mixture(s: float, theta: float, count: int, seed: int = 1) -> tuple[float, list]:
    """The lowest L1 distance any diffuse + two-GGX mixture reaches at this one (s, theta)
    (Nelder-Mead over the weights and roughnesses, on one fixed set of directions drawn from
    the lerp lobe, a cosine lobe and the uniform hemisphere): a bound on what an isotropic
    proxy can follow, however its weights depend on the incidence. Returns (L1, terms)."""
    wo = outgoing(theta)
    rng = np.random.default_rng(seed)
    uniform = rng.normal(size=(count, 3))
    uniform[:, 2] = np.abs(uniform[:, 2])
    dirs = np.concatenate([sampling.sample_lerp(wo, s, count, seed).astype(np.float64),
                           cosine_samples(count, rng), uniform])  # fmt: skip
    dirs = dirs[dirs[:, 2] > 1e-6]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    f = sampling.lerp_pdf(wo, s, dirs).astype(np.float64)
    cos = dirs[:, 2] / math.pi
    q = (f + cos + 0.5 / math.pi) / 3.0
    lobes = {}

    def ggx(r):
        key = round(min(max(r, 0.02), 1.0), 3)
        if key not in lobes:
            e = sampling.ggx_eval(wo, key * key, dirs).astype(np.float64)
            lobes[key] = e / np.mean(e / q)  # Multiscatter: scaled to unit albedo
        return lobes[key]

    def terms(p):
        m, r1, r2, g = np.clip(p, 0.0, 1.0)
        return [(m, "diffuse", None), ((1 - m) * (1 - g), "ggx", r1), ((1 - m) * g, "ggx", r2)]

    def distance(p):
        m, r1, r2, g = np.clip(p, 0.0, 1.0)
        lobe = m * cos + (1 - m) * ((1 - g) * ggx(r1) + g * ggx(r2))
        return float(np.mean(np.abs(f - lobe) / q))

    starts = ([0.1, 0.12, 0.5, 0.5], [0.0, 0.05, 0.4, 0.6], [0.3, 0.3, 0.6, 0.2])
    fits = [scipy.optimize.minimize(distance, x0, method="Nelder-Mead",
                                    options={"maxfev": 400}) for x0 in starts]  # fmt: skip
    best = min(fits, key=lambda r: r.fun)
    return float(best.fun), terms(best.x)


def single_lobe_terms(s: float, theta: float):
    """The old proxy: (1 - m) GGX(r) + m diffuse, the same at every incidence."""
    r, m = single_lobe.roughness(s), single_lobe.diffuse_mix(s)
    return [(m, "diffuse", None), (1.0 - m, "ggx", r)]


def calibrated_terms(s: float, theta: float):
    """The shipped proxy (addon/calibration.py) at cos(theta_o), its glossy normals unbent
    (its BEND columns ignored: bench/lobe_fit.py measures the bent proxy)."""
    return calibration.proxy_terms(s, math.cos(math.radians(theta)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=100_000, help="samples per lobe")
    parser.add_argument(
        "--histogram-count",
        type=int,
        default=400_000,
        help="samples per lobe of the 6-degree histogram distance",
    )
    parser.add_argument("--every", type=int, default=1, help="every n-th knot of the table")
    parser.add_argument(
        "--bound",
        type=float,
        nargs="*",
        default=(0.3, 0.5, 0.7),
        help="smoothnesses at which to fit the best mixture per incidence",
    )
    parser.add_argument("--write", action="store_true", help="store bench/results/...json")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    knots = [s for s in calibration.SMOOTHNESS if 0.0 < s < 1.0][args.every - 1 :: args.every]
    rows = []
    head = " ".join(f"{t:>5.0f}d" for t in INCIDENCES)
    print(f"L1 distance of the lobes (0 same, 2 disjoint), {args.count} samples per lobe")
    print(f"{'s':>5} | single lobe: {head} | calibrated: {head}")
    for s in knots:
        old = [l1_distance(s, t, single_lobe_terms(s, t), args.count) for t in INCIDENCES]
        new = [l1_distance(s, t, calibrated_terms(s, t), args.count) for t in INCIDENCES]
        hist_old = [histogram_distance(s, t, single_lobe_terms(s, t), args.histogram_count)
                    for t in INCIDENCES]  # fmt: skip
        hist_new = [histogram_distance(s, t, calibrated_terms(s, t), args.histogram_count)
                    for t in INCIDENCES]  # fmt: skip
        rows.append({"s": s, "single_lobe": old, "calibrated": new,
                     "histogram_single_lobe": hist_old, "histogram_calibrated": hist_new})  # fmt: skip
        print(f"{s:5.2f} |              "
              + " ".join(f"{d:6.3f}" for d in old) + " |             "
              + " ".join(f"{d:6.3f}" for d in new), flush=True)  # fmt: skip
        print("   6-degree bins |     "
              + " ".join(f"{d:6.3f}" for d in hist_old) + " |             "
              + " ".join(f"{d:6.3f}" for d in hist_new), flush=True)  # fmt: skip
    print("\nbest diffuse + two-GGX mixture fitted at each incidence alone (a bound):")
    bounds = []
    for s in args.bound:
        best = [best_mixture(s, t, args.count // 3)[0] for t in INCIDENCES]
        bounds.append({"s": s, "best_mixture": best})
        print(f"{s:5.2f} | " + " ".join(f"{d:6.3f}" for d in best), flush=True)
    elapsed = time.perf_counter() - start
    machine = f"{platform.machine()}, {os.cpu_count()} cores"
    print(f"{elapsed:.0f} s on {machine}")
    if args.write:
        with open(RESULTS_PATH, "w") as f:
            json.dump(
                {"incidences_degrees": INCIDENCES, "samples_per_lobe": args.count,
                 "histogram_cells": HISTOGRAM_SIDE**2, "histogram_samples": args.histogram_count,
                 "machine": machine, "seconds": elapsed, "knots": rows,
                 "best_mixture_per_incidence": bounds},
                f, indent=1,
            )  # fmt: skip
        print(f"wrote {RESULTS_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
