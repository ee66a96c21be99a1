"""Packing a checked Scene into the kernel's structs: Cycles' units turned into the kernel's
radiances (scene.py documents them), the triangle arrays, the camera and the frame.

The struct layouts are those of cpp_kernel/include/fastlerp/layout.h, read from the kernel
(layout.py); the materials and textures pack in materials.py, the registry's module.
"""

from __future__ import annotations

import math

import numpy as np

from . import _core
from .layout import dtype
from .scene import Scene

MODES = {"paper": 0, "nee": 1}
LIGHT_POINT, LIGHT_SUN, LIGHT_AREA, LIGHT_TRIANGLE, LIGHT_WORLD, LIGHT_ENV = range(6)
ENV_TABLE_MAX = (1024, 512)  # cells of the environment map's sampling table (w, h)
FLAG_CAMERA = 1
FLAG_SOFT_DISK = 2
FLAG_ELLIPSE = 4
# How NEE picks among bounded lights (layout.h FL_LIGHT_SAMPLER_*): by the light
# tree's importance at the shading point, or in proportion to power.
LIGHT_SAMPLERS = {"tree": 0, "power": 1}
SAMPLERS = tuple(_core.SAMPLERS)  # index = FL_SAMPLER_* (sampler.h): "sobol", "random"

LIGHT_DTYPE = dtype("Light")
FRAME_DTYPE = dtype("FrameParams")


def _luminance(rgb) -> float:
    r, g, b = rgb
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


# ---- materials, lights, triangles ---------------------------------------------------------------


def _bilinear_cells(a: np.ndarray, axis: int, limit: int) -> np.ndarray:
    """Means of the bilinear interpolation of ``a`` (texel centres at (i + 1/2) / n,
    repeating, as light/env.h's lookup) over 2n half-texel cells along ``axis``, or
    over the n texels when 2n exceeds ``limit``, or blocks of texels beyond n."""
    n = a.shape[axis]
    left = 0.75 * a + 0.25 * np.roll(a, 1, axis)  # a half texel runs linearly
    right = 0.75 * a + 0.25 * np.roll(a, -1, axis)  # from one centre to the next
    if 2 * n <= limit:
        return np.stack([left, right], axis=axis + 1).reshape(
            a.shape[:axis] + (2 * n,) + a.shape[axis + 1 :]
        )
    texel = 0.5 * (left + right)
    if n <= limit:
        return texel
    starts = (np.arange(limit) * n) // limit
    sizes = np.diff(np.append(starts, n)).reshape((-1,) + (1,) * (a.ndim - 1 - axis))
    return np.add.reduceat(texel, starts, axis=axis) / sizes


def env_table(scene: Scene) -> tuple[np.ndarray, int, int]:
    """The world's environment-map sampling table as texel words (light/env.h: the
    marginal CDF, the conditional CDFs, the density over (u, v) of mean 1) and its
    size (w, h); empty without a map. A cell holds the mean luminance of the map as
    the kernel looks it up (bilinear) over the cell, times the mean sin(theta) of
    its row: half-texel cells while the table fits ENV_TABLE_MAX, blocks of texels
    beyond. Texel values alone would give the half texel beside a bright texel,
    which the lookup lights by up to half its radiance, the density of its dim
    texel: rare light samples there of L / pdf hundreds of times the mean."""
    if "texture" not in scene.world:
        return np.zeros(0, np.uint32), 0, 0
    tex = scene.textures[scene.world["texture"]]
    px = tex.pixels[..., :3].astype(np.float64)
    if tex.pixels.dtype == np.uint8:
        px = px / 255.0
    if tex.colorspace == "srgb":
        px = np.where(px < 0.04045, np.maximum(px, 0) / 12.92, ((px + 0.055) / 1.055) ** 2.4)
    lum = np.maximum(px @ np.array([0.2126, 0.7152, 0.0722]), 0.0)
    cells = _bilinear_cells(_bilinear_cells(lum, 1, ENV_TABLE_MAX[0]), 0, ENV_TABLE_MAX[1])
    h, w = cells.shape
    # the mean of sin(theta) over row j, theta = pi (1 - v): row 0 at v = 0, the nadir
    edges = np.cos(math.pi * (1.0 - np.arange(h + 1) / h))
    sin_mean = (edges[1:] - edges[:-1]) * h / math.pi
    f = cells * sin_mean[:, None]
    if not f.sum() > 0:
        f = np.ones_like(f) * sin_mean[:, None]  # a black map: sample uniformly
    rows = f.sum(axis=1)
    marginal = np.concatenate([[0.0], np.cumsum(rows)]) / rows.sum()
    cond = np.zeros((h, w + 1))
    for j in range(h):
        c = np.concatenate([[0.0], np.cumsum(f[j])])
        cond[j] = c / c[-1] if c[-1] > 0 else np.linspace(0, 1, w + 1)
    density = f / f.mean()
    table = np.concatenate([marginal, cond.reshape(-1), density.reshape(-1)]).astype(np.float32)
    return table.view(np.uint32), w, h


def pack_lights(scene: Scene, env: tuple = (None, 0, 0)) -> np.ndarray:
    """Analytic lights and the world in the kernel's units (layout.h, struct Light);
    the kernel orders them and weighs their selection (lights.h). ``env``: the
    world's env_table, whose size its light records."""
    rows = []
    for li in scene.lights:
        row = np.zeros((), LIGHT_DTYPE)
        color = np.asarray(li["color"], np.float64)
        row["cos_half_spot"] = -1.0
        row["cos_radius"] = 1.0
        flags = FLAG_CAMERA if li.get("visible_camera", False) else 0
        kind = li["type"]
        if kind in ("point", "spot"):
            power, r = li["power"], li["radius"]
            row["type"] = LIGHT_POINT
            row["p"] = li["position"]
            row["radius"] = r
            if li.get("soft_falloff", True):
                flags |= FLAG_SOFT_DISK
            # Cycles: intensity P / (4 pi) per watt; the sphere (or soft disk)
            # of radius r has radiance P / (4 pi^2 r^2).
            row["radiance"] = color * power / (4 * math.pi * (math.pi * r * r if r > 0 else 1.0))
            if kind == "spot":
                cos_half = math.cos(0.5 * li["spot_size"])
                row["axis"] = li["direction"]
                row["cos_half_spot"] = cos_half
                row["spot_smooth"] = (1.0 - cos_half) * li["spot_blend"]
        elif kind == "sun":
            half = 0.5 * li["angle"]
            row["type"] = LIGHT_SUN
            row["axis"] = -np.asarray(li["direction"])  # toward the sun
            if half > 0:
                # Cycles: radiance S / (pi sin^2 a) gives irradiance S face on.
                row["cos_radius"] = math.cos(half)
                row["radiance"] = color * li["strength"] / (math.pi * math.sin(half) ** 2)
            else:
                row["radiance"] = color * li["strength"]
        else:  # area
            m = np.asarray(li["matrix"], np.float64)
            sx, sy = np.linalg.norm(m[:3, 0]), np.linalg.norm(m[:3, 1])
            ex, ey = li["size_x"] * sx, li["size_y"] * sy
            ellipse = li["shape"] in ("DISK", "ELLIPSE")
            area = ex * ey * (math.pi / 4 if ellipse else 1.0)
            row["type"] = LIGHT_AREA
            row["p"] = m[:3, 3]
            row["u"] = m[:3, 0] / sx * (0.5 * ex)
            row["v"] = m[:3, 1] / sy * (0.5 * ey)
            row["axis"] = -m[:3, 2] / np.linalg.norm(m[:3, 2])  # emits along -z
            if ellipse:
                flags |= FLAG_ELLIPSE
            row["area"] = area
            row["radiance"] = color * li["power"] / (math.pi * area)  # Cycles: P / (pi A)
        row["flags"] = flags
        rows.append(row)
    world = np.asarray(scene.world["color"], np.float64) * scene.world["strength"]
    if "texture" in scene.world:
        row = np.zeros((), LIGHT_DTYPE)
        row["type"] = LIGHT_ENV
        row["index"] = scene.world["texture"]
        row["radiance"] = [scene.world["strength"]] * 3
        r = scene.world["rotation"]
        row["p"] = [math.cos(r), math.sin(r), 0.0]
        row["u"] = [env[1], env[2], 0.0]
        row["cos_half_spot"] = -1.0
        row["cos_radius"] = 1.0
        rows.append(row)
    elif _luminance(world) > 0:
        row = np.zeros((), LIGHT_DTYPE)
        row["type"] = LIGHT_WORLD
        row["radiance"] = world
        row["cos_half_spot"] = -1.0
        row["cos_radius"] = 1.0
        rows.append(row)
    return np.array(rows, LIGHT_DTYPE) if rows else np.zeros(0, LIGHT_DTYPE)


def pack_uvs(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Per-corner texture coordinates (6 floats a triangle) and a has-uvs flag per
    triangle (both empty when no mesh has uvs)."""
    if not any(m.uvs is not None for m in scene.meshes):
        return np.zeros((0, 6), np.float32), np.zeros(0, np.uint32)
    uvs, flags = [], []
    for m in scene.meshes:
        if not len(m.indices):
            continue
        if m.uvs is None:
            uvs.append(np.zeros((len(m.indices), 6), np.float32))
        else:
            uvs.append(m.uvs[m.indices].reshape(-1, 6))
        flags.append(np.full(len(m.indices), m.uvs is not None, np.uint32))
    return (
        np.ascontiguousarray(np.concatenate(uvs), np.float32),
        np.ascontiguousarray(np.concatenate(flags), np.uint32),
    )


def pack_triangles(scene: Scene):
    corners, normals, smooth, material = [], [], [], []
    any_smooth = any(m.normals is not None for m in scene.meshes)
    for m in scene.meshes:
        if not len(m.indices):
            continue
        corners.append(m.vertices[m.indices].reshape(-1, 9))
        material.append(m.material)
        if m.normals is not None:
            normals.append(m.normals[m.indices].reshape(-1, 9))
            smooth.append(np.ones(len(m.indices), np.uint32))
        else:
            if any_smooth:
                normals.append(np.zeros((len(m.indices), 9), np.float32))
            smooth.append(np.zeros(len(m.indices), np.uint32))
    if not corners:
        return (
            np.zeros((0, 9), np.float32),
            np.zeros((0, 9), np.float32),
            np.zeros(0, np.uint32),
            np.zeros(0, np.uint32),
        )
    c = np.ascontiguousarray(np.concatenate(corners), np.float32)
    n = (
        np.ascontiguousarray(np.concatenate(normals), np.float32)
        if any_smooth
        else np.zeros((0, 9), np.float32)
    )
    return c, n, np.concatenate(smooth), np.ascontiguousarray(np.concatenate(material), np.uint32)


def clamp_radiance(scene: Scene, lights: np.ndarray, materials: np.ndarray) -> list[str]:
    """Clamp, in place, packed light radiances and material emissions beyond what a film
    sample holds (``_core.MAX_SAMPLE_RADIANCE``, W / (m^2 sr)); one warning per clamped one."""
    limit = np.float32(_core.MAX_SAMPLE_RADIANCE)
    names = [
        f"lights[{i}]" + (f" ({li['name']!r})" if "name" in li else "")
        for i, li in enumerate(scene.lights)
    ]
    names.append("world")
    warnings = []
    for field, rows, labels in (
        ("radiance", lights, names),
        (
            "emission",
            materials,
            [
                f"materials[{i}]" + (f" ({m['name']!r})" if "name" in m else "")
                for i, m in enumerate(scene.materials)
            ],
        ),
    ):
        for row, label in zip(rows, labels, strict=False):
            value = row[field]
            if np.all(value <= limit):  # NaN cannot occur: the scene was checked
                continue
            warnings.append(
                f"{label}: radiance {float(np.max(value)):.3g} W/(m^2 sr) is beyond the "
                f"kernel's limit of {float(limit):.3g}; clamped to it"
            )
            row[field] = np.minimum(value, limit)
    return warnings


# ---- camera and frame --------------------------------------------------------


def camera_window(camera: dict, width: int, height: int) -> tuple[float, float, float, float]:
    """Blender's view plane (left, right, bottom, top) at distance 1 (or world units
    for orthographic), from the sensor fit, shift and image aspect."""
    fit = camera["sensor_fit"]
    if fit == "AUTO":
        horizontal, sensor = width >= height, camera["sensor_width"]
    elif fit == "HORIZONTAL":
        horizontal, sensor = True, camera["sensor_width"]
    else:
        horizontal, sensor = False, camera["sensor_height"]
    if camera["type"] == "orthographic":
        half = 0.5 * camera["ortho_scale"]
    else:
        half = 0.5 * sensor / camera["lens"]
    if horizontal:
        hx, hy = half, half * height / width
    else:
        hx, hy = half * width / height, half
    dx, dy = 2 * half * camera["shift_x"], 2 * half * camera["shift_y"]
    return -hx + dx, hx + dx, -hy + dy, hy + dy


def pixel_window(film: dict) -> tuple[int, int, int, int]:
    """Rendered pixels (x0, y0, x1, y1), rows from the top, of Blender's border."""
    w, h = film["width"], film["height"]
    bx0, by0, bx1, by1 = film.get("border", [0.0, 0.0, 1.0, 1.0])
    x0, x1 = int(math.floor(bx0 * w)), int(math.floor(bx1 * w))
    yb0, yb1 = int(math.floor(by0 * h)), int(math.floor(by1 * h))
    y0, y1 = h - yb1, h - yb0
    if x1 <= x0 or y1 <= y0:
        raise ValueError(f"film.border {film.get('border')} covers no pixel of {w}x{h}")
    return x0, y0, x1, y1


def frame_params(
    scene: Scene,
    light_paths: dict,
    mode: str,
    seed: int,
    light_sampler: str = "tree",
    first_sample: int = 0,
    total_samples: int = int(_core.MAX_SAMPLES),  # the largest frame: any range fits
    sampler: str = "sobol",
) -> np.ndarray:
    """The FrameParams of a render; ``light_paths`` holds its fields max_bounces,
    max_diffuse_bounces, max_glossy_bounces, clamp_direct and clamp_indirect."""
    cam, film = scene.camera, scene.film
    m = np.asarray(cam["matrix"], np.float64)
    f = np.zeros((), FRAME_DTYPE)
    f["cam_origin"] = m[:3, 3]
    f["cam_x"] = m[:3, 0] / np.linalg.norm(m[:3, 0])
    f["cam_y"] = m[:3, 1] / np.linalg.norm(m[:3, 1])
    f["cam_z"] = m[:3, 2] / np.linalg.norm(m[:3, 2])
    f["cam_type"] = 1 if cam["type"] == "orthographic" else 0
    left, right, bottom, top = camera_window(cam, film["width"], film["height"])
    f["cam_left"], f["cam_right"], f["cam_bottom"], f["cam_top"] = left, right, bottom, top
    f["clip_start"] = cam["clip_start"]
    f["clip_end"] = min(cam["clip_end"], 3.0e38)
    f["width"], f["height"] = film["width"], film["height"]
    f["x0"], f["y0"], f["x1"], f["y1"] = pixel_window(film)
    f["max_diffuse_bounces"] = f["max_glossy_bounces"] = light_paths["max_bounces"]
    for name, value in light_paths.items():  # the per-kind limits default to max_bounces
        f[name] = value
    f["mode"] = MODES[mode]
    f["light_sampler"] = LIGHT_SAMPLERS[light_sampler]
    f["aperture_size"] = cam["aperture_radius"]
    f["focal_distance"] = cam["focus_distance"]
    f["aperture_blades"] = cam["aperture_blades"]
    f["aperture_rotation"] = cam["aperture_rotation"]
    f["inv_aperture_ratio"] = 1.0 / cam["aperture_ratio"]
    f["seed_lo"] = seed & 0xFFFFFFFF
    f["seed_hi"] = seed >> 32
    f["first_sample"] = first_sample
    f["total_samples"] = total_samples
    f["sampler_kind"] = SAMPLERS.index(sampler)
    return f
