"""One light of each kind over a white diffuse plane, with the irradiance it gives the
plane in closed form: the cases of the light unit tests (tests/kernel/test_lights.py)
and of their Vulkan counterpart (tests/vulkan/test_vulkan_lights.py).

The plane is z = 0 with normal +z; an orthographic camera looks down on the square
[-1, 1]^2. The closed forms: a point light I cos / d^2; a sphere, a disk facing the
point and a sun disk fully above the horizon send their vector irradiance, of
magnitude pi L sin^2 of the angular radius, along their axis (Nusselt); polygons
(rectangles, triangles, and the ellipse as a 720-gon) by Lambert's formula
E = L/2 sum_i angle(v_i, v_i+1) n . unit(v_i x v_i+1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import fastlerp_kernel as fk
import numpy as np
from fastlerp_kernel.procedural import look_at, uv_sphere
from stats import ALPHA, z_test_images

HALF = 1.0  # the camera sees [-HALF, HALF]^2 of the plane
NORMAL = np.array([0.0, 0.0, 1.0])


@dataclass
class LightCase:
    name: str
    light: dict | None  # a scene light, or None for an emissive triangle
    triangle: np.ndarray | None = None  # (3, 3) corners of an emissive triangle
    strength: float = 0.0  # its emission (radiance)


def _area_matrix(center, normal, x_axis, size_x, size_y):
    """Light-to-world matrix of an area light at center emitting along normal."""
    z = -np.asarray(normal, float) / np.linalg.norm(normal)  # lights emit along -z
    x = np.asarray(x_axis, float)
    x = x - z * (x @ z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, y, z, center
    return m, (size_x, size_y)


def _rect_corners(li):
    m = np.asarray(li["matrix"], float)
    u, v = 0.5 * li["size_x"] * m[:3, 0], 0.5 * li["size_y"] * m[:3, 1]
    c = m[:3, 3]
    return np.array([c - u - v, c + u - v, c + u + v, c - u + v])


def _ellipse_corners(li, n=720):
    m = np.asarray(li["matrix"], float)
    u, v = 0.5 * li["size_x"] * m[:3, 0], 0.5 * li["size_y"] * m[:3, 1]
    t = np.linspace(0, 2 * math.pi, n, endpoint=False)[:, None]
    # the inscribed n-gon has less area than the ellipse: scale it to the same area
    scale = math.sqrt(2 * math.pi / (n * math.sin(2 * math.pi / n)))
    return m[:3, 3] + scale * (np.cos(t) * u + np.sin(t) * v)


def lambert_irradiance(corners, radiance, points, normal=NORMAL):
    """Irradiance at points (N, 3) with unit normal of a Lambertian polygon (one side)."""
    v = corners[None, :, :] - points[:, None, :]
    v /= np.linalg.norm(v, axis=2, keepdims=True)
    w = np.roll(v, -1, axis=1)
    angle = np.arccos(np.clip(np.sum(v * w, axis=2), -1, 1))
    c = np.cross(v, w)
    c /= np.linalg.norm(c, axis=2, keepdims=True)
    return radiance * 0.5 * np.abs(np.sum(angle * (c @ normal), axis=1))


def _spot_attenuation(li, dir_from_light):
    cos_half = math.cos(0.5 * li["spot_size"])
    smooth = (1 - cos_half) * li["spot_blend"]
    axis = np.asarray(li["direction"], float)
    c = dir_from_light @ (axis / np.linalg.norm(axis))
    t = np.clip((c - cos_half) / smooth, 0, 1) if smooth > 0 else (c > cos_half) * 1.0
    return np.where(c <= cos_half, 0.0, t * t * (3 - 2 * t))


def irradiance(case: LightCase, points: np.ndarray) -> np.ndarray:
    """Closed-form irradiance of the case's light at points (N, 3) of the plane."""
    li = case.light
    if li is None:
        return lambert_irradiance(case.triangle, case.strength, points)
    kind = li["type"]
    if kind == "sun":
        d = -np.asarray(li["direction"], float)
        d /= np.linalg.norm(d)
        return li["strength"] * max(0.0, float(d @ NORMAL)) * np.ones(len(points))
    if kind == "area":
        corners = _ellipse_corners(li) if li["shape"] in ("DISK", "ELLIPSE") else _rect_corners(li)
        m = np.asarray(li["matrix"], float)
        area = (
            li["size_x"] * li["size_y"] * (math.pi / 4 if li["shape"] in ("DISK", "ELLIPSE") else 1)
        )
        return lambert_irradiance(corners, li["power"] / (math.pi * area), points) * (
            (points - m[:3, 3]) @ -m[:3, 2] > 0
        )
    to_light = np.asarray(li["position"], float) - points
    d2 = np.sum(to_light**2, axis=1)
    w = to_light / np.sqrt(d2)[:, None]
    cos = np.maximum(w @ NORMAL, 0.0)
    intensity = li["power"] / (4 * math.pi)
    r = li["radius"]
    if r == 0:
        e = intensity * cos / d2
    elif li.get("soft_falloff", True):  # the disk facing the point
        e = intensity / (math.pi * r * r) * math.pi * r * r / (d2 + r * r) * cos
    else:  # the sphere
        e = intensity / (math.pi * r * r) * math.pi * r * r / d2 * cos
    if kind == "spot":
        e = e * _spot_attenuation(li, -w)
    return e


def _cases() -> list[LightCase]:
    near_rect, size = _area_matrix([0.2, -0.1, 0.6], [0.3, 0.2, -1.0], [1, 0.2, 0], 1.2, 0.7)
    far_rect, far_size = _area_matrix([0.5, 0.3, 4.0], [0, 0, -1], [1, 0, 0], 0.15, 0.1)
    ellipse, ell_size = _area_matrix([-0.2, 0.1, 0.8], [0.1, -0.2, -1.0], [1, 1, 0], 1.0, 0.6)
    return [
        LightCase("point", {"type": "point", "position": [0.3, -0.2, 1.2], "power": 300.0,
                            "radius": 0.0}),
        LightCase("sphere", {"type": "point", "position": [-0.2, 0.3, 0.9], "power": 300.0,
                             "radius": 0.4, "soft_falloff": False}),
        LightCase("disk", {"type": "point", "position": [0.1, 0.4, 0.7], "power": 300.0,
                           "radius": 0.3, "soft_falloff": True}),
        LightCase("spot", {"type": "spot", "position": [0.0, 0.0, 1.5], "direction": [0.2, 0, -1],
                           "power": 500.0, "radius": 0.0, "spot_size": 1.2, "spot_blend": 0.4}),
        LightCase("sun", {"type": "sun", "direction": [0.3, -0.4, -0.866], "strength": 3.0,
                          "angle": 0.3}),
        LightCase("sun_delta", {"type": "sun", "direction": [-0.3, 0.1, -0.95], "strength": 2.0,
                                "angle": 0.0}),
        LightCase("rectangle_near", {"type": "area", "matrix": near_rect.tolist(), "power": 60.0,
                                     "shape": "RECTANGLE", "size_x": size[0], "size_y": size[1]}),
        LightCase("rectangle_far", {"type": "area", "matrix": far_rect.tolist(), "power": 60.0,
                                    "shape": "RECTANGLE", "size_x": far_size[0],
                                    "size_y": far_size[1]}),
        LightCase("ellipse", {"type": "area", "matrix": ellipse.tolist(), "power": 60.0,
                              "shape": "ELLIPSE", "size_x": ell_size[0], "size_y": ell_size[1]}),
        LightCase("triangle_near", None,
                  np.array([[1.1, -0.8, 0.3], [1.3, 0.9, 0.6], [1.05, 0.2, 1.0]]), 4.0),
        LightCase("triangle_far", None,
                  np.array([[2.0, 2.0, 5.0], [2.2, 2.0, 5.0], [2.0, 2.3, 5.1]]), 40.0),
    ]  # fmt: skip


CASES = _cases()


def scene(case: LightCase, pixels: int = 6) -> fk.Scene:
    """The white plane under the case's light, seen from above."""
    s = fk.Scene()
    s.set_camera(type="orthographic", matrix=look_at((0, 0, 5), (0, 0, 0), (0, 1, 0)),
                 ortho_scale=2 * HALF, clip_start=0.1, clip_end=100.0)  # fmt: skip
    s.set_film(pixels, pixels)
    white = s.add_material({"type": "diffuse", "color": [1.0, 1.0, 1.0]})
    big = 10.0
    s.add_mesh(np.array([[-big, -big, 0], [big, -big, 0], [big, big, 0], [-big, big, 0]], float),
               np.array([[0, 1, 2], [0, 2, 3]]), white)  # fmt: skip
    if case.light is not None:
        s.add_light(case.light)
    else:
        glow = s.add_material({"type": "emission", "color": [1.0, 1.0, 1.0],
                               "strength": case.strength})  # fmt: skip
        s.add_mesh(case.triangle, np.array([[0, 1, 2]]), glow)
    return s


def pixel_irradiance(case: LightCase, pixels: int = 6, sub: int = 12) -> np.ndarray:
    """Mean irradiance over each pixel's footprint (rows top first), (pixels, pixels)."""
    step = 2 * HALF / pixels
    offsets = (np.arange(sub) + 0.5) / sub
    out = np.zeros((pixels, pixels))
    for row in range(pixels):
        for col in range(pixels):
            xs = -HALF + (col + offsets) * step
            ys = HALF - (row + offsets) * step
            gx, gy = np.meshgrid(xs, ys)
            pts = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
            out[row, col] = irradiance(case, pts).mean()
    return out


def assert_renders_irradiance_over_pi(case: LightCase, backend: str = "cpu") -> None:
    """A render of the case's lit plane (NEE, direct light only) is irradiance / pi: the
    white Lambertian plane's radiance, per pixel, at the family-wise level ALPHA over the
    cases."""
    r = fk.render(scene(case), samples=256, max_bounces=0, seed=4, backend=backend)
    expected = pixel_irradiance(case) / math.pi
    res = z_test_images(
        r.combined[..., 0], r.variance[..., 0], r.count, expected, 0.0, 1,
        alpha=ALPHA / len(CASES),
    )  # fmt: skip
    assert res.passed, f"{case.name} on {backend}: {res.summary()}"


def env_pixels(h=32, w=64):
    """An environment map (RGBA, linear): a dim sky-blue map with a small bright patch
    (4 x 4 texels) high in the sky."""
    px = np.zeros((h, w, 4), np.float32)
    px[..., :3] = [0.05, 0.07, 0.1]
    px[..., 3] = 1
    px[h - 8 : h - 4, 10:14, :3] = [40.0, 32.0, 25.0]
    return px


def many_lights_scene(n_points: int = 40, n_areas: int = 20, rings: int = 12) -> fk.Scene:
    """The lit plane under points, spots and area lights of random power scattered
    above it, a sun and an emissive sphere of triangles."""
    rng = np.random.default_rng(5)
    s = scene(CASES[0])
    s.lights.clear()
    for i in range(n_points):
        li = {"type": "point", "position": [*rng.uniform(-3, 3, 2), rng.uniform(0.3, 2)],
              "power": float(rng.uniform(5, 200)), "radius": float(rng.choice([0.0, 0.1]))}  # fmt: skip
        if i % 4 == 0:
            li.update(type="spot", direction=[0.0, 0.0, -1.0], spot_size=0.8, spot_blend=0.2)
        s.add_light(li)
    for _ in range(n_areas):
        m, size = _area_matrix([*rng.uniform(-3, 3, 2), rng.uniform(0.5, 2)],
                                  [*rng.uniform(-0.5, 0.5, 2), -1], [1, 0, 0], 0.4, 0.3)  # fmt: skip
        s.add_light({"type": "area", "matrix": m.tolist(), "power": float(rng.uniform(5, 100)),
                     "shape": "RECTANGLE", "size_x": size[0], "size_y": size[1]})  # fmt: skip
    # an infinite light: a sun takes the share of all bounded lights together
    s.add_light({"type": "sun", "direction": [0.3, 0.2, -0.93], "strength": 0.5, "angle": 0.1})
    v, i, _ = uv_sphere(rings, 0.3, (1.5, -1.5, 0.8))
    glow = s.add_material({"type": "emission", "color": [1.0, 0.8, 0.6], "strength": 5.0})
    s.add_mesh(v, i, glow)
    return s
