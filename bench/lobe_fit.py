"""Fit the Cycles proxy of the Fast Lerp node in lobe space (no renders).

For each smoothness knot s and the incidences of INCIDENCES, the lerp lobe's f cos
(the kernel's sampler, whose weight is 1, so its directions are its f cos) and each
candidate proxy lobe's f cos (the kernel's GGX sampler, scaled to unit albedo as in
bench/lobe_distance.py, plus the cosine lobe) are binned into cells of equal solid
angle (bench/lobe_distance._bin_masses) at SIDE x SIDE cells, about 3 degrees, and
summed into the coarser cells of SCALES, about 6 and 12 degrees. The distance of two
lobes at one incidence is the mean over those scales of the L1 distance of their
masses: the error of the reflected radiance under lights of about those sizes. It ranks
the single-lobe proxy against the floored image-fit table as the 96-pixel renders of
bench/proxy_accuracy.py do at 6 of the 8 spheres where the two differ by more than half
a point (misses: standard s = 0.3 by 0.003, unseen s = 0.9); 3 or 24 degree cells
alone, or all four scales, at 5 of 8 (README, Calibration). The proxy's
weights depend on mu = cos(theta_o) exactly as addon/calibration.ProxyTable does
(clamped lines in 1 - mu); each incidence counts with the share of a sphere's pixels
seen there (sin 2 theta). Every proxy is a linear mix of precomputed lobes (GGX at a
grid of roughnesses and of bent normals, linearly interpolated between them), so the fit
is cheap.

A bent glossy lobe reflects about n' = normalize(n + k v) (v toward the viewer, k =
clamp(BEND + BEND_SLOPE (1 - mu), 0, 1)), which turns its mirror direction from r toward
n as the lerp lobe leans: n' lies alpha = atan2(k sin theta, 1 + k cos theta) from n,
a fraction alpha / theta of the incidence that BEND_FRACTIONS grids (k = 1: 1/2, mirror
along n). Its f cos is Cycles' (the Glossy BSDF about n', unit albedo there as Multiscatter
GGX keeps it), less what falls below the geometric surface, which Cycles drops
(kernel/closure/bsdf.h, bsdf_eval: no reflection below Ng); Cycles' normal correction
(ensure_valid_specular_reflection) leaves n' alone, since bending toward v keeps the mirror
direction between r and v, above the surface.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize
from fastlerp_kernel import sampling

from bench import lobe_distance, single_lobe

SIDE = 48
BEND_FRACTIONS = tuple(np.round(np.arange(0.0, 0.5001, 0.05), 4))  # alpha / theta, k in [0, 1]
SCALES = (2, 4)  # cells summed per side: about 6 and 12 degrees
INCIDENCES = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0)
ROUGHNESS_GRID = tuple(np.round(np.concatenate([np.arange(0.02, 0.3, 0.02),
                                                np.arange(0.3, 1.0001, 0.05)]), 4))  # fmt: skip
BOUNDS = {"ROUGHNESS": (0.02, 1.0), "DIFFUSE_MIX": (0.0, 1.0), "DIFFUSE_SLOPE": (-1.0, 1.0),
          "ROUGHNESS_2": (0.02, 1.0), "GLOSSY_2": (0.0, 1.0), "GLOSSY_2_SLOPE": (-1.0, 1.0),
          "BEND": (0.0, 1.0), "BEND_SLOPE": (-1.0, 1.0), "BEND_2": (0.0, 1.0),
          "BEND_2_SLOPE": (-1.0, 1.0)}  # fmt: skip
BENDS = ("BEND", "BEND_SLOPE", "BEND_2", "BEND_2_SLOPE")
STAGES = {
    "single lobe": ("ROUGHNESS", "DIFFUSE_MIX"),
    "incidence diffuse": ("ROUGHNESS", "DIFFUSE_MIX", "DIFFUSE_SLOPE"),
    "second lobe": tuple(n for n in BOUNDS if n not in BENDS),
    "bent normals": BENDS,
}
# Stages whose differential evolution varies only their names, Nelder-Mead then all of BOUNDS.
POLISH_ALL = ("bent normals",)
UNUSED = {"DIFFUSE_SLOPE": 0.0, "GLOSSY_2": 0.0, "GLOSSY_2_SLOPE": 0.0,
          **dict.fromkeys(BENDS, 0.0)}  # fmt: skip


def incidence_weights(incidences=INCIDENCES) -> np.ndarray:
    """Share of a sphere's pixels near each incidence: density sin 2 theta, trapezoid cells."""
    t = np.radians(incidences)
    edges = np.concatenate([[0.0], (t[1:] + t[:-1]) / 2, [math.pi / 2]])
    w = np.sin(edges[1:]) ** 2 - np.sin(edges[:-1]) ** 2
    return w / w.sum()


def masses(dirs, weights) -> np.ndarray:
    return lobe_distance._bin_masses(dirs, weights, SIDE).reshape(SIDE, SIDE)


def coarse(m: np.ndarray, k: int) -> np.ndarray:
    n = m.shape[-1] // k
    return m.reshape(*m.shape[:-2], n, k, n, k).sum(axis=(-3, -1))


def bend_alpha(k, theta):
    """Angle (radians) from n of n' = normalize(n + k v), v at theta (radians) from n."""
    return np.arctan2(k * np.sin(theta), 1.0 + k * np.cos(theta))


def bend_fraction(k, theta):
    """alpha / theta of n' = normalize(n + k v) (bend_alpha; 0 at normal incidence), elementwise,
    theta in radians: the grid coordinate of a bent lobe."""
    theta = np.asarray(theta, dtype=float)
    alpha = bend_alpha(np.clip(k, 0.0, 1.0), theta)
    return np.where(theta > 0.0, alpha / np.maximum(theta, 1e-12), 0.0)


def bent_ggx_masses(theta: float, fraction: float, roughness: float, count: int, seed: int):
    """Masses of the unit-albedo GGX lobe about n' tilted toward v by fraction * theta
    (degrees), as Cycles evaluates it: f cos about n', nothing below the geometric surface."""
    a = math.radians(theta) * fraction
    dirs, w = sampling.sample_ggx(lobe_distance.outgoing(theta - math.degrees(a)),
                                  roughness * roughness, count, seed)  # fmt: skip
    dirs, w = dirs.astype(np.float64), w.astype(np.float64)
    w = w / w.sum()
    x = dirs[:, 0] * math.cos(a) + dirs[:, 2] * math.sin(a)
    z = -dirs[:, 0] * math.sin(a) + dirs[:, 2] * math.cos(a)
    return masses(np.stack([x, dirs[:, 1], z], 1), np.where(z > 0.0, w, 0.0))


class Lobes:
    """Cell masses of the lerp lobe, the cosine lobe and the GGX grid (roughness x bend) at
    every incidence."""

    def __init__(self, count: int = 200_000, lerp_count: int = 1_500_000, seed: int = 1,
                 incidences=INCIDENCES, fractions=BEND_FRACTIONS):  # fmt: skip
        self.incidences, self.lerp_count, self.seed = incidences, lerp_count, seed
        self.mu = np.cos(np.radians(incidences))
        self.theta = np.radians(incidences)
        self.weights = incidence_weights(incidences)
        self.fractions = np.array(fractions)
        rng = np.random.default_rng(seed)
        cos = lobe_distance.cosine_samples(4 * count, rng)
        self.diffuse = masses(cos, np.full(len(cos), 1.0 / len(cos)))
        self.bent = np.zeros((len(incidences), len(fractions), len(ROUGHNESS_GRID), SIDE, SIDE))
        for i, theta in enumerate(incidences):
            for f, fraction in enumerate(fractions):
                for j, r in enumerate(ROUGHNESS_GRID):
                    if theta == 0.0 and f > 0:  # no bend at normal incidence
                        self.bent[i, f, j] = self.bent[i, 0, j]
                    else:
                        self.bent[i, f, j] = bent_ggx_masses(theta, fraction, r, count,
                                                             seed + 7 * j + 1)  # fmt: skip
        self.ggx = self.bent[:, 0]
        self.grid = np.array(ROUGHNESS_GRID)
        self._lerp = {}

    def lerp(self, s: float) -> np.ndarray:
        if s not in self._lerp:
            out = np.zeros((len(self.incidences), SIDE, SIDE))
            for i, theta in enumerate(self.incidences):
                wo = lobe_distance.outgoing(theta)
                dirs = sampling.sample_lerp(wo, s, self.lerp_count, self.seed + 3)
                out[i] = masses(dirs.astype(np.float64), np.full(len(dirs), 1.0 / len(dirs)))
            self._lerp[s] = out
        return self._lerp[s]

    @staticmethod
    def _cell(grid, x):
        """(j, t): x lies a fraction t of the way from grid[j] to grid[j + 1] (clamped)."""
        x = min(max(float(x), grid[0]), grid[-1])
        j = min(int(np.searchsorted(grid, x, side="right")) - 1, len(grid) - 2)
        return j, (x - grid[j]) / (grid[j + 1] - grid[j])

    def ggx_at(self, r: float, bend=None) -> np.ndarray:
        """GGX masses at roughness r, every incidence, about n + k v with k = ``bend`` (one
        per incidence, none: n); linear between grid roughnesses and bend fractions."""
        j, t = self._cell(self.grid, r)
        if bend is None or not np.any(np.asarray(bend) > 0.0):
            return (1.0 - t) * self.ggx[:, j] + t * self.ggx[:, j + 1]
        fraction = bend_fraction(bend, self.theta)
        out = np.empty((len(self.incidences), SIDE, SIDE))
        for i, fi in enumerate(fraction):
            q, u = self._cell(self.fractions, fi)
            b = self.bent[i]
            out[i] = ((1.0 - u) * ((1.0 - t) * b[q, j] + t * b[q, j + 1])
                      + u * ((1.0 - t) * b[q + 1, j] + t * b[q + 1, j + 1]))  # fmt: skip
        return out

    def proxy(self, p: dict) -> np.ndarray:
        """Masses of the proxy with the columns ``p`` at every incidence."""
        x = 1.0 - self.mu
        m = np.clip(p["DIFFUSE_MIX"] + p["DIFFUSE_SLOPE"] * x, 0.0, 1.0)[:, None, None]
        g = np.clip(p["GLOSSY_2"] + p["GLOSSY_2_SLOPE"] * x, 0.0, 1.0)[:, None, None]
        glossy = (1.0 - g) * self.ggx_at(p["ROUGHNESS"], p["BEND"] + p["BEND_SLOPE"] * x)
        if np.any(g > 0.0):
            glossy = glossy + g * self.ggx_at(p["ROUGHNESS_2"], p["BEND_2"] + p["BEND_2_SLOPE"] * x)
        return m * self.diffuse + (1.0 - m) * glossy

    def per_incidence(self, s: float, p: dict, scales=SCALES) -> np.ndarray:
        """The distance at each incidence: mean over ``scales`` of the cells' L1."""
        diff = self.lerp(s) - self.proxy(p)
        return np.mean([np.abs(coarse(diff, k)).sum(axis=(-2, -1)) for k in scales], axis=0)

    def distance(self, s: float, p: dict, scales=SCALES) -> float:
        return float(self.weights @ self.per_incidence(s, p, scales))


def clipped(p: dict) -> dict:
    return {k: min(max(float(v), BOUNDS[k][0]), BOUNDS[k][1]) for k, v in p.items()}


def ordered_lobes(kept: dict, second: bool) -> None:
    """In place: without a second lobe its roughness and bend are the first's; with one, the same proxy
    with the lobes named so that the first is the rougher at every knot (1 - clamp(y) =
    clamp(1 - y)), so that the columns interpolate between knots (bench/calibrate.py too)."""
    if not second:
        kept["ROUGHNESS_2"] = kept["ROUGHNESS"]
        kept["BEND_2"], kept["BEND_2_SLOPE"] = kept["BEND"], kept["BEND_SLOPE"]
    elif kept["ROUGHNESS_2"] > kept["ROUGHNESS"]:
        kept["ROUGHNESS"], kept["ROUGHNESS_2"] = kept["ROUGHNESS_2"], kept["ROUGHNESS"]
        kept["GLOSSY_2"], kept["GLOSSY_2_SLOPE"] = 1.0 - kept["GLOSSY_2"], -kept["GLOSSY_2_SLOPE"]
        kept["BEND"], kept["BEND_2"] = kept["BEND_2"], kept["BEND"]
        kept["BEND_SLOPE"], kept["BEND_2_SLOPE"] = kept["BEND_2_SLOPE"], kept["BEND_SLOPE"]


def fit_knot(lobes: Lobes, s: float, gain: float = 0.01, scales=SCALES, seed: int = 1) -> dict:
    """The proxy at one interior knot: each stage of STAGES (differential evolution over its
    names, then Nelder-Mead over them, or over all of BOUNDS for POLISH_ALL) kept only where
    it lowers the distance by ``gain``."""
    kept = {"ROUGHNESS": single_lobe.roughness(s), "DIFFUSE_MIX": single_lobe.diffuse_mix(s),
            "ROUGHNESS_2": single_lobe.roughness(s), **UNUSED}  # fmt: skip
    kept_d, used, found = None, [], {}
    for stage, names in STAGES.items():

        def cost(v, names=names, kept=kept):
            return lobes.distance(s, clipped({**kept, **dict(zip(names, v, strict=True))}), scales)

        result = scipy.optimize.differential_evolution(
            cost, [BOUNDS[n] for n in names], seed=seed, tol=1e-4, polish=False,
            maxiter=60 if stage in POLISH_ALL else 150, x0=[kept[n] for n in names])  # fmt: skip
        start = {**kept, **dict(zip(names, result.x, strict=True))}
        polished = tuple(BOUNDS) if stage in POLISH_ALL else names

        def polish_cost(v, names=polished, start=start):
            return lobes.distance(s, clipped({**start, **dict(zip(names, v, strict=True))}), scales)

        result = scipy.optimize.minimize(polish_cost, [start[n] for n in polished],
                                         method="Nelder-Mead",
                                         options={"xatol": 1e-4, "fatol": 1e-6,
                                                  "maxfev": 200 * len(polished)})  # fmt: skip
        params = clipped({**start, **dict(zip(polished, result.x, strict=True))})
        d = lobes.distance(s, params, scales)
        found[stage] = d
        if kept_d is None or kept_d - d > gain:
            kept, kept_d = params, d
            used.append(stage)
    ordered_lobes(kept, "second lobe" in used)
    return {"s": s, **kept, "terms": used, "lobe_distance": found, "lobe_distance_fit": kept_d,
            "lobe_distance_per_incidence": lobes.per_incidence(s, kept, scales).tolist()}  # fmt: skip


def fit(knots, log, lobes: Lobes | None = None, scales=SCALES) -> list[dict]:
    """Table entries (bench/calibrate.py's form) fitted in lobe space at every knot."""
    lobes = lobes or Lobes()
    table = []
    for s in knots:
        if s == 0.0:
            entry = {"s": s, "ROUGHNESS": 1.0, "DIFFUSE_MIX": 1.0, "ROUGHNESS_2": 1.0, **UNUSED,
                     "lobe_distance_fit": 0.0}  # fmt: skip
        elif s == 1.0:
            entry = {"s": s, "ROUGHNESS": 0.0, "DIFFUSE_MIX": 0.0, "ROUGHNESS_2": 0.0, **UNUSED,
                     "lobe_distance_fit": 0.0}  # fmt: skip
        else:
            entry = fit_knot(lobes, s, scales=scales)
            r = single_lobe.roughness(s)
            single = {"ROUGHNESS": r, "DIFFUSE_MIX": single_lobe.diffuse_mix(s),
                      "ROUGHNESS_2": r, **UNUSED}  # fmt: skip
            entry["lobe_distance_single_lobe"] = lobes.distance(s, single, scales)
            entry["lobe_distance_per_incidence_single_lobe"] = lobes.per_incidence(
                s, single, scales).tolist()  # fmt: skip
            log(f"lobe fit s={s:g}: single lobe {entry['lobe_distance_single_lobe']:.3f}, "
                + ", ".join(f"{k} {v:.3f}" for k, v in entry["lobe_distance"].items())
                + f"; kept {', '.join(entry['terms'])}: "
                + " ".join(f"{k} {entry[k]:.3f}" for k in BOUNDS))  # fmt: skip
        table.append(entry)
    return table
