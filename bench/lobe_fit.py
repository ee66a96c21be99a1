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
grid of roughnesses, linearly interpolated between them), so the fit is cheap.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize
from fastlerp_kernel import sampling

from bench import lobe_distance, single_lobe

SIDE = 48
SCALES = (2, 4)  # cells summed per side: about 6 and 12 degrees
INCIDENCES = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0)
ROUGHNESS_GRID = tuple(np.round(np.concatenate([np.arange(0.02, 0.3, 0.01),
                                                np.arange(0.3, 1.0001, 0.025)]), 4))  # fmt: skip
BOUNDS = {"ROUGHNESS": (0.02, 1.0), "DIFFUSE_MIX": (0.0, 1.0), "DIFFUSE_SLOPE": (-1.0, 1.0),
          "ROUGHNESS_2": (0.02, 1.0), "GLOSSY_2": (0.0, 1.0), "GLOSSY_2_SLOPE": (-1.0, 1.0)}  # fmt: skip
STAGES = {
    "single lobe": ("ROUGHNESS", "DIFFUSE_MIX"),
    "incidence diffuse": ("ROUGHNESS", "DIFFUSE_MIX", "DIFFUSE_SLOPE"),
    "second lobe": tuple(BOUNDS),
}
UNUSED = {"DIFFUSE_SLOPE": 0.0, "GLOSSY_2": 0.0, "GLOSSY_2_SLOPE": 0.0}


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


class Lobes:
    """Cell masses of the lerp lobe, the cosine lobe and the GGX grid at every incidence."""

    def __init__(self, count: int = 300_000, lerp_count: int = 1_500_000, seed: int = 1,
                 incidences=INCIDENCES):  # fmt: skip
        self.incidences, self.lerp_count, self.seed = incidences, lerp_count, seed
        self.mu = np.cos(np.radians(incidences))
        self.weights = incidence_weights(incidences)
        rng = np.random.default_rng(seed)
        cos = lobe_distance.cosine_samples(4 * count, rng)
        self.diffuse = masses(cos, np.full(len(cos), 1.0 / len(cos)))
        self.ggx = np.zeros((len(incidences), len(ROUGHNESS_GRID), SIDE, SIDE))
        for i, theta in enumerate(incidences):
            wo = lobe_distance.outgoing(theta)
            for j, r in enumerate(ROUGHNESS_GRID):
                dirs, w = sampling.sample_ggx(wo, r * r, count, seed + 7 * j + 1)
                w = w.astype(np.float64)
                self.ggx[i, j] = masses(dirs.astype(np.float64), w / w.sum())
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

    def ggx_at(self, r: float) -> np.ndarray:
        """GGX masses at roughness r, every incidence (linear between grid roughnesses)."""
        r = min(max(r, self.grid[0]), self.grid[-1])
        j = min(int(np.searchsorted(self.grid, r, side="right")) - 1, len(self.grid) - 2)
        t = (r - self.grid[j]) / (self.grid[j + 1] - self.grid[j])
        return (1.0 - t) * self.ggx[:, j] + t * self.ggx[:, j + 1]

    def proxy(self, p: dict) -> np.ndarray:
        """Masses of the proxy with the columns ``p`` at every incidence."""
        x = 1.0 - self.mu
        m = np.clip(p["DIFFUSE_MIX"] + p["DIFFUSE_SLOPE"] * x, 0.0, 1.0)[:, None, None]
        g = np.clip(p["GLOSSY_2"] + p["GLOSSY_2_SLOPE"] * x, 0.0, 1.0)[:, None, None]
        glossy = (1.0 - g) * self.ggx_at(p["ROUGHNESS"])
        if np.any(g > 0.0):
            glossy = glossy + g * self.ggx_at(p["ROUGHNESS_2"])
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
    """In place: without a second lobe its roughness is the first's; with one, the same proxy
    with the lobes named so that the first is the rougher at every knot (1 - clamp(y) =
    clamp(1 - y)), so that the columns interpolate between knots (bench/calibrate.py too)."""
    if not second:
        kept["ROUGHNESS_2"] = kept["ROUGHNESS"]
    elif kept["ROUGHNESS_2"] > kept["ROUGHNESS"]:
        kept["ROUGHNESS"], kept["ROUGHNESS_2"] = kept["ROUGHNESS_2"], kept["ROUGHNESS"]
        kept["GLOSSY_2"], kept["GLOSSY_2_SLOPE"] = 1.0 - kept["GLOSSY_2"], -kept["GLOSSY_2_SLOPE"]


def fit_knot(lobes: Lobes, s: float, gain: float = 0.01, scales=SCALES, seed: int = 1) -> dict:
    """The proxy at one interior knot: each stage of STAGES (differential evolution, then
    Nelder-Mead) kept only where it lowers the distance by ``gain``."""
    kept = {"ROUGHNESS": single_lobe.roughness(s), "DIFFUSE_MIX": single_lobe.diffuse_mix(s),
            "ROUGHNESS_2": single_lobe.roughness(s), **UNUSED}  # fmt: skip
    kept_d, used, found = None, [], {}
    for stage, names in STAGES.items():

        def cost(v, names=names, kept=kept):
            return lobes.distance(s, clipped({**kept, **dict(zip(names, v, strict=True))}), scales)

        result = scipy.optimize.differential_evolution(
            cost, [BOUNDS[n] for n in names], seed=seed, tol=1e-4, maxiter=150, polish=False,
            x0=[kept[n] for n in names])  # fmt: skip
        result = scipy.optimize.minimize(cost, result.x, method="Nelder-Mead",
                                         options={"xatol": 1e-4, "fatol": 1e-6})  # fmt: skip
        params = clipped({**kept, **dict(zip(names, result.x, strict=True))})
        d = lobes.distance(s, params, scales)
        found[stage] = d
        if kept_d is None or kept_d - d > gain:
            kept, kept_d = params, d
            used.append(stage)
    ordered_lobes(kept, "second lobe" in used)
    return {"s": s, **kept, "terms": used, "lobe_distance": found, "lobe_distance_fit": kept_d}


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
            log(f"lobe fit s={s:g}: single lobe {entry['lobe_distance_single_lobe']:.3f}, "
                + ", ".join(f"{k} {v:.3f}" for k, v in entry["lobe_distance"].items())
                + f"; kept {', '.join(entry['terms'])}: "
                + " ".join(f"{k} {entry[k]:.3f}" for k in BOUNDS))  # fmt: skip
        table.append(entry)
    return table
