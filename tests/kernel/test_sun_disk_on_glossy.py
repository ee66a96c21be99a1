"""A sun of 0.15 rad angular diameter on GGX floors (roughness 0.1 and 0.3), its disk inside
the highlight and 20-30 degrees off it: next-event estimation and BSDF-only sampling each
match the exact direct light, the sun's radiance times the integral of GGX's f cos over
the disk (adaptive quadrature, tests/stats.py), seen by an oblique orthographic camera so
that every pixel has the same view direction.

An earlier NEE-against-BSDF comparison on such a floor disagreed in many pixels off the
highlight. The cause is the comparison, not the kernel: there a BSDF sample reaches the
disk with probability 1e-5 to 3e-4 (3.2e-4 in the roughness 0.1 case here), so 16384
samples see it a few times or not at all, and their sample variance misses the tail (the
mean of a rare event is not normal at that count). Here the BSDF-only side is compared
only where it reaches the disk often (probability 0.96 and 0.25)."""

from __future__ import annotations

import math

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel.procedural import look_at, quad
from stats import ALPHA, integrate_cells, z_test_images

ANGLE = 0.15  # angular diameter, rad
HALF = 0.5 * ANGLE
STRENGTH = 3.0  # W/m^2 at normal incidence
COLOR = 0.9
VIEW = math.radians(60.0)  # from the floor's normal
# (roughness, degrees of the disk's centre above the mirror direction, BSDF-only too)
CASES = [(0.1, 0.0, True), (0.1, 20.0, False), (0.3, 0.0, True), (0.3, 30.0, False)]
N_TESTS = sum(2 if bsdf else 1 for *_, bsdf in CASES)
WO = np.array([0.0, -math.sin(VIEW), math.cos(VIEW)])


def _to_sun(offset_deg: float) -> np.ndarray:
    elevation = math.pi / 2 - VIEW + math.radians(offset_deg)
    return np.array([0.0, math.cos(elevation), math.sin(elevation)])


def _exact(roughness: float, to_sun: np.ndarray) -> float:
    """COLOR * L * integral over the disk of GGX f cos, in (cos theta, phi) about the
    disk's axis (d omega = d cos d phi)."""
    t = np.cross(to_sun, [1.0, 0.0, 0.0])
    t /= np.linalg.norm(t)
    b = np.cross(to_sun, t)

    def f(c, phi):
        s = np.sqrt(np.maximum(0.0, 1.0 - c * c))
        d = (s * np.cos(phi))[:, None] * t + (s * np.sin(phi))[:, None] * b
        d = d + c[:, None] * to_sun
        return fk.ggx_eval(WO, roughness**2, d).astype(np.float64)

    cells = integrate_cells(f, [math.cos(HALF), 1.0], np.linspace(0, 2 * math.pi, 9), rtol=1e-6)
    radiance = STRENGTH / (math.pi * math.sin(HALF) ** 2)  # Cycles: irradiance S face on
    return COLOR * radiance * float(cells.values.sum())


def _scene(roughness: float, to_sun: np.ndarray) -> fk.Scene:
    s = fk.Scene()
    s.add_material({"type": "ggx", "color": [COLOR] * 3, "roughness": roughness})
    v, i = quad(40.0)
    s.add_mesh(v, i, 0, name="floor")
    s.add_light({"type": "sun", "direction": (-to_sun).tolist(), "strength": STRENGTH,
                 "angle": ANGLE})  # fmt: skip
    s.set_world([0.0, 0.0, 0.0], 0.0)
    s.set_camera(type="orthographic", matrix=look_at(tuple(5.0 * WO), (0, 0, 0)), ortho_scale=1.0)
    s.set_film(4, 4)
    return s


def _pooled(r: fk.RenderResult):
    """The image's mean radiance (one view direction everywhere), its per-sample
    variance and sample count, red channel."""
    return r.combined[..., 0].mean(), r.variance[..., 0].mean(), float(r.count.sum())


@pytest.mark.parametrize(("roughness", "offset", "bsdf_too"), CASES)
def test_sun_disk_nee_and_bsdf_sampling_match_the_exact_direct_light(roughness, offset, bsdf_too):
    to_sun = _to_sun(offset)
    exact = _exact(roughness, to_sun)
    assert exact > 0.01  # the disk lights the floor in every case
    prepared = fk.prepare(_scene(roughness, to_sun))
    runs = {"nee": fk.render(prepared, samples=4096, max_bounces=0, mode="nee", seed=1)}
    if bsdf_too:
        runs["bsdf"] = fk.render(prepared, samples=65536, max_bounces=0, mode="paper", seed=2)
    for name, r in runs.items():
        mean, var, n = _pooled(r)
        res = z_test_images(mean, var, n, exact, 0.0, 1, alpha=ALPHA / N_TESTS)
        assert res.passed, f"{name}: {mean:.6g} against exact {exact:.6g}: {res.summary()}"
