"""Fit Fast Lerp's colour and smoothness s to a measured BRDF (issue 15; README, "Fitting a
measured BRDF").

Both stages minimise the paper's relative error sum|A - B| / sum|B|, B the measured side:

1. BRDF space (``fit_brdf``): the lerp lobe's f cos = colour p_s(wi) (bsdf.h: its weight is the
   colour, so f cos is the colour times the sampler's density) against the table's f cos, over
   fixed incidences weighted as a sphere's image shows them (density 2 mu of mu = cos theta_o)
   and fixed directions drawn from a mixture of the cosine lobe and lerp lobes of several s
   (each term divided by the mixture's density: a Monte Carlo integral over the hemisphere).
   At a given s the best colour is, per channel, a weighted median; s is searched on
   x = -log10(1 - s), first on a grid, then by Brent's method.
2. Images (``refine_on_images``): the calibration's scene (bench/calibrate.py: a sphere on a
   dark floor under the world alone, a large and a small area light, rebuilt here as kernel
   scenes because the kernel does not import bpy) is rendered with the measured material, the
   reference, and with Fast Lerp. s is searched again around stage 1's with common random
   numbers, the colour a per-channel gain at each s (the weighted median of reference over
   render on the sphere). Fresh renders (another seed) of the result and of stage 1's s decide
   between them (the search's noise can move s by more than the images tell apart: on a
   48-pixel sphere, s = 0.97 and 0.99 differ by less than the noise of 256 samples); the
   residual is the winner's, beside the noise floor of the two renders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import _core, procedural
from ._checks import integer, real, rgb
from .materials import check_material
from .render import render
from .sampling import lerp_pdf, sample_lerp
from .scene import Scene

# s is searched on x = -log10(1 - s) in [0, X_MAX]: s from 0 to 0.9999 (s = 1, a Dirac mirror,
# has no density to compare).
X_MAX = 4.0
# The lerp lobes mixed into the directions' proposal (with the cosine lobe).
PROPOSAL_SMOOTHNESS = (0.3, 0.6, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995, 0.998, 0.999)
COSINE_SHARE = 0.25


def smoothness_of(x: float) -> float:
    return 1.0 - 10.0 ** (-float(x))


def x_of(s: float) -> float:
    return -math.log10(max(1.0 - float(s), 10.0**-X_MAX))


@dataclass
class Fit:
    """Fitted Fast Lerp parameters and the relative error they leave.

    ``residual`` is the final stage's (images when refined, else BRDF space); ``noise_floor``
    the error two renders of one image have from noise alone (0 in BRDF space)."""

    color: tuple[float, float, float]
    smoothness: float
    residual: float
    stage: str
    brdf_residual: float
    noise_floor: float = 0.0
    evaluations: int = 0
    history: list = field(default_factory=list, repr=False)

    def __iter__(self):  # color, s, residual = fit_measured(...)
        return iter((self.color, self.smoothness, self.residual))


def _weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    """The minimiser c of sum w |c - v| (w >= 0); 0 when every weight is 0."""
    keep = weights > 0
    if not np.any(keep):
        return 0.0
    order = np.argsort(values[keep])
    v, w = values[keep][order], weights[keep][order]
    cumulative = np.cumsum(w)
    return float(v[np.searchsorted(cumulative, 0.5 * cumulative[-1])])


def _best_gain(model: np.ndarray, target: np.ndarray, weight: np.ndarray, hi: float) -> float:
    """g in [0, hi] minimising sum weight |g model - target| (model, target, weight >= 0)."""
    positive = model > 0
    g = _weighted_median(
        np.where(positive, target / np.where(positive, model, 1.0), 0.0), weight * model
    )
    return min(max(g, 0.0), hi)


def lerp_brdf(color, s):
    """The lerp lobe as a BRDF ``fn(wo, wi) -> f (n, 3)`` (merl.tabulate takes it): f =
    colour p_s(wi) / cos theta_i, one density call per distinct wo (the recovery tests
    tabulate it and fit it back)."""
    color = np.asarray(rgb("color", color), np.float64)
    s = real("s", s, 0.0, 1.0)

    def fn(wo, wi):
        wo = np.ascontiguousarray(wo, np.float32).reshape(-1, 3)
        wi = np.ascontiguousarray(wi, np.float32).reshape(-1, 3)
        p = np.zeros(len(wi))
        starts = np.flatnonzero(np.r_[True, np.any(wo[1:] != wo[:-1], axis=1)])
        for a, b in zip(starts, np.r_[starts[1:], len(wo)], strict=True):
            p[a:b] = _core.lerp_pdf(wo[a], s, wi[a:b])
        return (p / np.maximum(wi[:, 2], 1e-9))[:, None] * color

    return fn


# ---- stage 1: BRDF space ---------------------------------------------------------------------


class Directions:
    """The fixed quadrature of the BRDF-space error: for each incidence wo_j (weight w_j) the
    directions wi with 1 / (their proposal density), and the measured f cos there."""

    def __init__(self, brdf, incidences: int = 8, count: int = 8192, seed: int = 1):
        incidences = integer("incidences", incidences, 1, 64)
        count = integer("count", count, 64, 1 << 20)
        # Gauss-Legendre in mu on (0, 1) for the image density 2 mu.
        nodes, weights = np.polynomial.legendre.leggauss(incidences)
        mu = 0.5 * (nodes + 1.0)
        self.incidence_weight = weights * mu  # 0.5 w * 2 mu
        self.wo = np.stack([np.sqrt(1.0 - mu**2), np.zeros_like(mu), mu], -1)
        rng = np.random.default_rng(seed)
        n_cos = int(COSINE_SHARE * count)
        n_lerp = (count - n_cos) // len(PROPOSAL_SMOOTHNESS)
        self.wi, self.inv_q, self.measured = [], [], []
        for j, wo in enumerate(self.wo):
            u = rng.random((n_cos, 2))
            r, phi = np.sqrt(u[:, 0]), 2.0 * math.pi * u[:, 1]
            cosine = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1.0 - u[:, 0])], -1)
            lerp = [
                sample_lerp(wo, s, n_lerp, seed * 1000 + 17 * j + k).astype(np.float64)
                for k, s in enumerate(PROPOSAL_SMOOTHNESS)
            ]
            wi = np.concatenate([cosine, *lerp])
            wi = wi[wi[:, 2] > 1e-6]
            wi /= np.linalg.norm(wi, axis=1, keepdims=True)
            q = COSINE_SHARE * wi[:, 2] / math.pi
            for s in PROPOSAL_SMOOTHNESS:
                q += (1.0 - COSINE_SHARE) / len(PROPOSAL_SMOOTHNESS) * lerp_pdf(wo, s, wi)
            f = np.asarray(brdf.eval(np.broadcast_to(wo, wi.shape), wi), np.float64)
            if f.shape != (len(wi), 3) or not np.all(np.isfinite(f)):
                raise ValueError("the measured BRDF's eval must return finite (n, 3) values")
            self.wi.append(wi.astype(np.float32))
            self.inv_q.append(self.incidence_weight[j] / q)
            self.measured.append(np.maximum(f, 0.0) * wi[:, 2:3])
        self.total = float(
            sum(np.sum(v[:, None] * m) for v, m in zip(self.inv_q, self.measured, strict=True))
        )
        if not self.total > 0.0:
            raise ValueError("the measured BRDF reflects nothing at the fit's directions")

    def error(self, s: float) -> tuple[float, np.ndarray]:
        """(relative error, colour) of the lerp lobe at s with its best colour."""
        p = [
            lerp_pdf(wo, s, wi).astype(np.float64) for wo, wi in zip(self.wo, self.wi, strict=True)
        ]
        p_all, v_all = np.concatenate(p), np.concatenate(self.inv_q)
        m_all = np.concatenate(self.measured)
        color = np.array([_best_gain(p_all, m_all[:, k], v_all, 1.0) for k in range(3)])
        error = float(np.sum(v_all[:, None] * np.abs(p_all[:, None] * color - m_all)))
        return error / self.total, color


GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def _search(cost, lo: float, hi: float, grid: int, tol: float = 2e-3) -> tuple[float, int]:
    """x in [lo, hi] minimising cost: the best of a grid, then golden-section search between
    its neighbours (no scipy: Blender's Python has numpy only). Returns (x, evaluations)."""
    xs = np.linspace(lo, hi, grid)
    values = [cost(float(x)) for x in xs]
    i = int(np.argmin(values))
    best_x, best = float(xs[i]), values[i]
    a, b = float(xs[max(i - 1, 0)]), float(xs[min(i + 1, grid - 1)])
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    fc, fd = cost(c), cost(d)
    evaluations = grid + 2
    while b - a > tol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - GOLDEN * (b - a)
            fc = cost(c)
        else:
            a, c, fc = c, d, fd
            d = a + GOLDEN * (b - a)
            fd = cost(d)
        evaluations += 1
    for x, f in ((c, fc), (d, fd)):
        if f < best:
            best_x, best = x, f
    return best_x, evaluations


def fit_brdf(brdf, incidences: int = 8, count: int = 8192, seed: int = 1) -> Fit:
    """Stage 1: colour and s of the lerp lobe whose f cos is nearest the BRDF's, in the
    paper's relative error over the hemisphere and the incidences a sphere shows.
    ``brdf.eval(wo, wi)`` takes unit (n, 3) arrays (normal +z) and returns (n, 3) RGB f."""
    directions = Directions(brdf, incidences, count, seed)
    memo = {}

    def cost(x):
        memo[x] = directions.error(smoothness_of(x))
        return memo[x][0]

    x, evaluations = _search(cost, 0.0, X_MAX, 17)
    error, color = memo[x] if x in memo else directions.error(smoothness_of(x))
    s = smoothness_of(x)
    return Fit(tuple(float(c) for c in color), s, error, "brdf", error, 0.0, evaluations)


# ---- stage 2: images --------------------------------------------------------------------------

# The calibration's set-ups (bench/calibrate.py SETUPS): world strength, and an area light
# (position, power W, side m) aimed at the sphere, or none.
SETUPS = {
    "world": (1.0, None),
    "large area light": (0.03, ((3.5, -3.0, 4.5), 400.0, 4.0)),
    "small area light": (0.03, ((-3.5, 3.0, 3.0), 150.0, 1.0)),
}
SPHERE_CENTRE = (0.0, 0.0, 1.0)
FLOOR_COLOR = (0.25, 0.25, 0.25)


def setup_scene(name: str, material: dict, size: int) -> Scene:
    """The calibration set-up ``name`` with ``material`` on the sphere (material 0)."""
    world, light = SETUPS[name]
    scene = Scene()
    scene.add_material(material)
    floor = scene.add_material({"type": "diffuse", "color": list(FLOOR_COLOR)})
    v, i, n = procedural.uv_sphere(64, 1.0, SPHERE_CENTRE)
    scene.add_mesh(v, i, 0, normals=n, name="sphere")
    v, i = procedural.quad(40.0)
    scene.add_mesh(v, i, floor, name="floor")
    if light is not None:
        position, power, side = light
        matrix = procedural.look_at(position, SPHERE_CENTRE)
        scene.add_light(
            {"type": "area", "matrix": matrix, "power": power, "shape": "SQUARE", "size_x": side}
        )
    scene.set_world([1.0, 1.0, 1.0], world)
    e = math.radians(12.0)
    eye = (0.0, -6.0 * math.cos(e), 1.0 + 6.0 * math.sin(e))
    scene.set_camera(type="perspective", matrix=procedural.look_at(eye, SPHERE_CENTRE), lens=95.0)
    scene.set_film(size, size)
    return scene


def sphere_coverage(scene: Scene, samples: int = 64) -> np.ndarray:
    """(H, W) share of each pixel whose camera ray first hits material 0 (an emitter of 1
    there, everything else black, no bounce)."""
    masked = Scene(meshes=scene.meshes, camera=scene.camera, film=scene.film)
    masked.materials = [{"type": "emission", "color": [1.0, 1.0, 1.0], "strength": 1.0}]
    masked.materials += [{"type": "emission", "color": [0.0, 0.0, 0.0], "strength": 0.0}] * (
        len(scene.materials) - 1
    )
    result = render(masked, samples=samples, max_bounces=0, mode="paper", seed=7)
    return np.clip(result.combined[..., 0].astype(np.float64), 0.0, 1.0)


@dataclass
class Images:
    """Renders of one kind of material in every set-up: means and variances of the means."""

    mean: list
    variance: list


def render_setups(material: dict, size: int, samples: int, seed: int, mode: str,
                  bounces: int) -> Images:  # fmt: skip
    means, variances = [], []
    for name in SETUPS:
        result = render(setup_scene(name, material, size), samples=samples,
                        max_bounces=bounces, mode=mode, seed=seed)  # fmt: skip
        count = np.maximum(result.count, 1).astype(np.float64)[..., None]
        means.append(result.combined[..., :3].astype(np.float64))
        variances.append(result.variance.astype(np.float64) / count)
    return Images(means, variances)


def image_error(images: Images, reference: Images, masks, gain=(1.0, 1.0, 1.0)) -> float:
    """Mean over the set-ups of the relative error of gain x images against the reference
    on the sphere."""
    gain = np.asarray(gain, np.float64)
    errors = [
        np.sum(m[..., None] * np.abs(gain * a - b)) / np.sum(m[..., None] * np.abs(b))
        for a, b, m in zip(images.mean, reference.mean, masks, strict=True)
    ]
    return float(np.mean(errors))


def noise_floor(images: Images, reference: Images, masks) -> float:
    """The relative error two renders of one image have from noise alone, sqrt(2/pi) sum sigma
    / sum|B| on the sphere (addon/compare/metrics.noise_floor), averaged over the set-ups."""
    floors = [
        math.sqrt(2.0 / math.pi)
        * np.sum(m[..., None] * np.sqrt(va + vb))
        / np.sum(m[..., None] * np.abs(b))
        for va, vb, b, m in zip(
            images.variance, reference.variance, reference.mean, masks, strict=True
        )
    ]
    return float(np.mean(floors))


def _gains(images: Images, reference: Images, masks, color) -> np.ndarray:
    """Per channel, the gain of the renders nearest the reference (colour stays in [0, 1])."""
    hi = [1.0 / c if c > 0 else 0.0 for c in color]
    out = []
    for k in range(3):
        model = np.concatenate([a[..., k].ravel() for a in images.mean])
        target = np.concatenate([b[..., k].ravel() for b in reference.mean])
        weight = np.concatenate([np.broadcast_to(m, a.shape[:2]).ravel()
                                 for a, m in zip(images.mean, masks, strict=True)])  # fmt: skip
        out.append(_best_gain(model, target, weight, hi[k]))
    return np.array(out)


def refine_on_images(reference_material: dict, start: Fit, size: int = 48, samples: int = 64,
                     reference_samples: int = 512, mode: str = "nee", bounces: int = 4,
                     span: float = 1.5, seed: int = 3, log=None) -> Fit:  # fmt: skip
    """Stage 2: s within ``span`` of stage 1's (in x = -log10(1 - s)) and the colour that
    minimise the relative error of Fast Lerp renders against renders of
    ``reference_material`` (a kernel material, e.g. the ``measured`` kind) in the
    calibration's set-ups; the residual from independent renders at the result."""
    size = integer("size", size, 8, 512)
    color0 = np.maximum(np.asarray(start.color, np.float64), 1e-3)
    masks = [sphere_coverage(setup_scene(n, reference_material, size)) for n in SETUPS]
    reference = render_setups(reference_material, size, reference_samples, seed + 1, mode,
                              bounces)  # fmt: skip
    history = []

    def lerp(color, s, samples, seed):
        material = {"type": "lerp", "color": [float(c) for c in color], "smoothness": s}
        return render_setups(material, size, samples, seed, mode, bounces)

    def cost(x):
        s = smoothness_of(x)
        images = lerp(color0, s, samples, seed)  # one seed for every s: common random numbers
        gain = _gains(images, reference, masks, color0)
        error = image_error(images, reference, masks, gain)
        history.append((s, error, tuple(color0 * gain)))
        if log is not None:
            log(f"fit: s={s:.4f} colour {tuple(round(c, 3) for c in color0 * gain)} "
                f"error {error:.2%}")  # fmt: skip
        return error

    x0 = x_of(start.smoothness)
    lo, hi = max(0.0, x0 - span), min(X_MAX, x0 + span)
    x, evaluations = _search(cost, lo, hi, 7, tol=0.02)
    s = smoothness_of(x)
    color = np.asarray(min((h for h in history if h[0] == s), key=lambda h: h[1])[2])
    # Independent renders at the result and at stage 1's s (its colour refined the same way):
    # the noise of the search's renders can move s by more than the images can tell apart,
    # so stage 1's s is kept unless the fresh renders say the new one is better.
    candidates = []
    for s_try, c_try in ((s, color), (start.smoothness, color0)):
        images = lerp(c_try, s_try, samples, seed)
        c_try = np.clip(c_try * _gains(images, reference, masks, c_try), 0.0, 1.0)
        check = lerp(c_try, s_try, reference_samples, seed + 101)
        candidates.append((image_error(check, reference, masks), s_try, c_try, check))
        evaluations += 2
    residual, s, color, check = min(candidates, key=lambda c: c[0])
    floor = noise_floor(check, reference, masks)
    return Fit(tuple(float(c) for c in color), s, residual, "images", start.brdf_residual,
               floor, start.evaluations + evaluations, history)  # fmt: skip


def fit_measured(brdf, reference_material: dict | None = None, *, images: bool = True,
                 log=None, **image_options) -> Fit:  # fmt: skip
    """Fast Lerp's colour and s for the measured BRDF ``brdf`` (``brdf.eval(wo, wi)``, as
    ``merl.read`` returns): the BRDF-space fit, refined on rendered images of
    ``reference_material`` (by default the kernel's ``measured`` material of ``brdf``, which
    must then be a merl.MerlBRDF) when ``images``.
    Unpacks as (colour, s, residual)."""
    if reference_material is None:
        reference_material = {"type": "measured", "brdf": brdf}
    if images:
        reference_material = check_material("reference_material", reference_material)
    start = fit_brdf(brdf)
    if log is not None:
        log(f"fit: BRDF space s={start.smoothness:.4f} "
            f"colour {tuple(round(c, 3) for c in start.color)} error {start.residual:.2%}")  # fmt: skip
    if not images:
        return start
    return refine_on_images(reference_material, start, log=log, **image_options)
