"""Parity of the light functions: light_parity.comp on a Vulkan device against the CPU.

For every light case of tests/light_cases.py, a constant world, an environment map and
the many-lights scene, under both light samplers (the tree and the power CDF), the same
queries go to ``fastlerp_kernel.light_records`` on both backends (the same light_api.h
code over the same packed scene) and every record is compared field by field:

- bit-identical: the integer fields (``valid``, ``delta``, the picked ``index``), and
  every field of the ops whose math is integer or float arithmetic done in the same
  order (+, -, *, / and sqrt, correctly rounded on the CPU and on lavapipe): the pick
  and its pmfs (``pick``, ``pick_pmf``: the light tree's importance and traversal, the
  power CDF's binary search) and ``light_intersect`` / ``light_background`` without
  MIS (the environment map aside, below);
- within ARITH_ULPS float32 ulps: the other fields that need no transcendental function
  (the radiance of samples and hits, the distance of a hit): a GPU may round a division
  or a square root differently (Vulkan allows 2.5 ulp for x / y, and a compiler may
  fuse a * b + c); 3 ulps measured on lavapipe;
- within TRANSCENDENTAL_REL relative: the densities, and the MIS-weighted radiance that
  contains them. Solid angles go through atan (fl_triangle_solid_angle) and the cone and
  disk samplers through sin and cos, which Vulkan only asks to be within 4096 ulp (atan)
  or 2^-11 absolute (sin, cos); lavapipe's atan is off by about 2e-5 relative (a near
  triangle's 1 / solid angle: 8.270925 on the GPU, 8.270772 on the CPU, 8.2707725 in
  float64), and the largest difference measured is 4.3e-5;
- directions and shadow-ray lengths of samples: within DIRECTION_TOL (absolute per
  component, relative for the length) for all but OUTLIER_SHARE of them, and within
  DIRECTION_WORST for all. Arvo's spherical triangles and the spherical rectangles of
  Urena et al. are ill-conditioned in places (cos b' from a difference of products, then
  sqrt(1 - cos^2)), which turns the GPU's sin / cos error into a direction error: 3.2% of
  a near triangle's samples beyond 1e-5, the worst 3.9e-4 here (5.6e-4 seen at other
  points), though a one-step move of the uniforms moves the CPU sample by under 2e-7
  there: the error is the GPU's transcendentals, not the sample's sensitivity to its
  uniforms;
- the environment map's radiance at a direction: within ENV_UV_TOL in (u, v) times the
  map's gradient (plus TRANSCENDENTAL_REL): the lookup's (u, v) come from atan and acos,
  and beside the bright patch a texel step is 800-fold; measured 1.2e-5 in (u, v). The
  map's density is constant per cell of its sampling table, so where a direction lies
  within ENV_UV_TOL of a cell edge the two backends may read either cell: there (under
  5% of the records; 2.3% measured) the density of a hit, and the MIS weight built on it, are not
  compared.

A scene's kernel light types are read back from the packed lights, and a test fails if
a light type of the kernel (_core.LIGHT_TYPES) or a case of light_cases.py has no parity
case here.
"""

from __future__ import annotations

import fastlerp_kernel as fk
import light_cases as lc
import numpy as np
import pytest
from fastlerp_kernel import _core
from fastlerp_kernel.lights import LIGHT_OPS, LIGHT_TYPES
from fastlerp_kernel.packing import FLAG_ELLIPSE, FLAG_SOFT_DISK

ARITH_ULPS = 4
TRANSCENDENTAL_REL = 1e-4
DIRECTION_TOL = 1e-5
DIRECTION_WORST = 2e-3
OUTLIER_SHARE = 0.05
ENV_UV_TOL = 5e-5
ENV_STRENGTH = 1.5
N = 1024
SAMPLERS = ("tree", "power")


def _world_scene():
    s = lc.scene(lc.CASES[0])
    s.set_world([0.3, 0.3, 0.3], 1.0)  # in the lights buffer, never light-sampled
    return s


def _env_scene():
    s = lc.scene(next(c for c in lc.CASES if c.name == "sun"))
    s.set_world([0, 0, 0], ENV_STRENGTH, texture=s.add_texture(lc.env_pixels(), "linear", "sky"),
                rotation=0.4)  # fmt: skip
    return s


def _env_gradient() -> float:
    """A bound of |d radiance / d (u, v)| of the map's bilinear lookup: the largest step
    between neighbouring texels times the texels per unit of u or v, times the strength."""
    px = lc.env_pixels()[..., :3].astype(np.float64)
    steps = max(np.abs(np.diff(px, axis=0)).max(), np.abs(np.diff(px, axis=1)).max())
    return steps * max(px.shape[:2]) * ENV_STRENGTH


SCENES = {c.name: (lambda c=c: lc.scene(c)) for c in lc.CASES}
SCENES.update(world=_world_scene, env=_env_scene, many_lights=lc.many_lights_scene)


@pytest.fixture(scope="module")
def prepared():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = fk.prepare(SCENES[name]())
        return cache[name]

    return get


def _ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| in float32 ulps of the larger magnitude; 0 where both are equal (infinities too)."""
    a64, b64 = a.astype(np.float64), b.astype(np.float64)
    big = np.minimum(np.maximum(np.abs(a), np.abs(b)), np.finfo(np.float32).max)
    with np.errstate(over="ignore"):  # the spacing at FLT_MAX (dist of an infinite light)
        diff = np.abs(a64 - b64) / np.spacing(big.astype(np.float32)).astype(np.float64)
    return np.where(a == b, 0.0, diff)


def _rel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a64, b64 = a.astype(np.float64), b.astype(np.float64)
    scale = np.maximum(np.abs(a64), np.abs(b64))
    return np.where(a == b, 0.0, np.abs(a64 - b64) / np.where(scale > 0, scale, 1.0))


def _env_cell_edges(prepared, dirs: np.ndarray) -> np.ndarray:
    """Where a direction's (u, v) (env_uv of light/env.h) lies within ENV_UV_TOL of a cell
    edge of the map's sampling table: the piecewise-constant density may be either cell's."""
    row = next(r for r in prepared.lights if int(r["type"]) == LIGHT_TYPES["env"])
    (c, s), (w, h) = row["p"][:2].astype(np.float64), row["u"][:2].astype(np.float64)
    x = c * dirs[:, 0] - s * dirs[:, 1]
    y = s * dirs[:, 0] + c * dirs[:, 1]
    u = 0.5 - np.arctan2(y, x) / (2 * np.pi)
    v = 1.0 - np.arccos(np.clip(dirs[:, 2], -1, 1)) / np.pi

    def near(t, cells):
        f = t * cells
        return np.abs(f - np.round(f)) <= ENV_UV_TOL * cells

    return near(u, w) | near(v, h)


def _check(what: str, cpu: dict, gpu: dict, classes: dict, exempt=None) -> None:
    """Every field of the records within the tolerance of its class; the densities (and
    the radiance weighted by them) of the records in ``exempt`` (on an environment map's
    cell edge) are not compared."""
    assert cpu.keys() == gpu.keys(), what
    for key, c in cpu.items():
        g = gpu[key]
        if exempt is not None and classes.get(key) in ("transcendental", "texel"):
            assert exempt.mean() < 0.05, f"{what}: {exempt.mean():.3f} on cell edges"
            c, g = c[~exempt], g[~exempt]
        assert g.dtype == c.dtype and g.shape == c.shape, f"{what} {key}"
        kind = "exact" if c.dtype.kind != "f" else classes.get(key, "arith")
        at = f"{what}: {key}"
        if kind == "exact":
            bad = np.flatnonzero((c != g).reshape(len(c), -1).any(axis=1))
            assert bad.size == 0, f"{at} differs at {bad.size} records, first {bad[0]}: " \
                                  f"cpu {c[bad[0]]} gpu {g[bad[0]]}"  # fmt: skip
        elif kind == "arith":
            err = _ulps(c, g)
            assert err.max() <= ARITH_ULPS, f"{at} off by {err.max():.0f} ulps"
        elif kind == "transcendental":
            err = _rel(c, g)
            assert err.max() <= TRANSCENDENTAL_REL, f"{at} off by {err.max():.2e} relative"
        elif kind == "texel":  # the map's radiance at a direction
            err = np.abs(c.astype(np.float64) - g)
            allowed = _env_gradient() * ENV_UV_TOL + TRANSCENDENTAL_REL * np.abs(c)
            worst = (err / allowed).max()
            assert worst <= 1, f"{at} off by {worst:.2f} x the allowed {ENV_UV_TOL} in (u, v)"
        else:  # a sampled direction or distance
            err = np.abs(c.astype(np.float64) - g) if key == "wi" else _rel(c, g)
            err = err.reshape(len(c), -1).max(axis=1)
            share = (err > DIRECTION_TOL).mean()
            assert (
                share <= OUTLIER_SHARE and err.max() <= DIRECTION_WORST
            ), f"{at}: {share:.3f} of the records beyond {DIRECTION_TOL}, worst {err.max():.2e}"


PICK_CLASSES = {"pmf": "exact", "pmf_of_index": "exact"}
SAMPLE_CLASSES = {"wi": "direction", "dist": "direction", "pdf": "transcendental"}


def _queries(prepared, seed: int):
    """Shading points on and above the plane, normals mostly up, uniforms, one light each."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.uniform(-1.5, 1.5, (N, 2)), rng.uniform(0, 1.5, (N, 1))], axis=1)
    x[: N // 2, 2] = 0.0  # half on the plane
    normal = rng.normal(size=(N, 3))
    normal[:, 2] = np.abs(normal[:, 2]) + 0.5
    u = np.minimum(rng.random((N, 3)), 1 - 2**-24).astype(np.float32)
    dirs = rng.normal(size=(N, 3))
    light = np.arange(N) % prepared.core.light_count
    return x.astype(np.float32), normal, u, dirs / np.linalg.norm(dirs, axis=1)[:, None], light


def _both(prepared, op, *args, backend, **kw):
    cpu = fk.light_records(prepared, op, *args, **kw)
    gpu = fk.light_records(prepared, op, *args, backend=backend, **kw)
    return cpu, gpu


@pytest.mark.parametrize("sampler", SAMPLERS)
@pytest.mark.parametrize("name", list(SCENES))
def test_light_records_on_vulkan_equal_the_cpu_records(vk_backend, prepared, name, sampler):
    p = prepared(name)
    x, n, u, dirs, light = _queries(p, seed=len(name))
    kw = {"light_sampler": sampler, "backend": vk_backend}
    what = f"{name} ({sampler})"
    texel = {"radiance": "texel"} if name == "env" else {}

    cpu, gpu = _both(p, "sample", x, n, u, **kw)
    _check(f"{what} sample", cpu, gpu, SAMPLE_CLASSES | PICK_CLASSES | texel)
    toward = np.where(cpu["valid"][:, None] != 0, cpu["wi"], dirs)  # rays that find lights

    one, gpu_one = _both(p, "sample_one", x, n, u, light=light, **kw)
    _check(f"{what} sample_one", one, gpu_one, SAMPLE_CLASSES | texel)
    _check(f"{what} pick", *_both(p, "pick", x, n, u, **kw), PICK_CLASSES)
    _check(f"{what} pick_pmf", *_both(p, "pick_pmf", x, n, u, light=light, **kw), PICK_CLASSES)

    at_light = np.where(one["valid"][:, None] != 0, one["wi"], dirs)
    hit, gpu_hit = _both(p, "hit_one", x, n, at_light, light=light, **kw)
    edges = _env_cell_edges(p, at_light) if texel else None
    _check(f"{what} hit_one", hit, gpu_hit, {"pdf": "transcendental"} | texel, edges)
    points_only = ("point", "spot", "sun_delta")  # delta lights: no ray finds them
    assert (hit["t"] > 0).mean() > 0.2 or name in points_only, f"{what}: few rays hit"

    rng = np.random.default_rng(3)
    tmax = np.where(rng.random(N) < 0.5, np.float32(3e38), rng.uniform(0.1, 3.0, N))
    bsdf_pdf = rng.uniform(0.0, 2.0, N)
    for op in ("intersect", "background"):
        for mis in (False, True):
            for camera in (False, True):
                c, g = _both(p, op, x, n, toward, tmax=tmax, bsdf_pdf=bsdf_pdf, use_mis=mis,
                             camera_ray=camera, **kw)  # fmt: skip
                classes = {"radiance": "transcendental" if mis else "exact"}
                edges = None
                if op == "background" and texel:  # the map's radiance, and its density
                    classes = {"radiance": "texel"}
                    edges = _env_cell_edges(p, toward) if mis else None
                _check(f"{what} {op} mis={mis} camera={camera}", c, g, classes, edges)


def test_every_light_type_and_case_has_a_parity_case(prepared):
    assert set(LIGHT_OPS) == {"sample", "sample_one", "pick", "pick_pmf", "hit_one",
                              "intersect", "background"}  # fmt: skip
    assert {c.name for c in lc.CASES} <= set(SCENES), "a light case has no parity case"
    seen_types, seen_shapes = set(), set()
    for name in SCENES:
        lights = prepared(name).lights
        for row in lights:
            seen_types.add(int(row["type"]))
            if int(row["type"]) == LIGHT_TYPES["point"]:
                radius = float(row["radius"])
                spot = float(row["cos_half_spot"]) > -1
                disk = bool(int(row["flags"]) & FLAG_SOFT_DISK)
                seen_shapes.add("spot" if spot else "point" if radius == 0 else
                                "disk" if disk else "sphere")  # fmt: skip
            if int(row["type"]) == LIGHT_TYPES["area"]:
                seen_shapes.add("ellipse" if int(row["flags"]) & FLAG_ELLIPSE else "rectangle")
        if prepared(name).core.light_count > len(lights):
            seen_types.add(LIGHT_TYPES["triangle"])  # the emissive triangles follow
    missing = {k for k, v in LIGHT_TYPES.items() if v not in seen_types}
    assert not missing, f"light types without a parity case: {sorted(missing)}"
    shapes = {"point", "sphere", "disk", "spot", "rectangle", "ellipse"}
    assert shapes <= seen_shapes, f"shapes without a parity case: {sorted(shapes - seen_shapes)}"
    assert len(_core.LIGHT_TYPES) == len(LIGHT_TYPES)
