"""Scene description of the Fast Lerp kernel, filled from numpy arrays.

All positions are world space, in metres; the world is Blender's (+z up, right
handed). Units of lights and emission are Cycles' so that a scene exported from
Blender is as bright as Cycles renders it.

A scene holds:

``meshes``
    triangle meshes: ``vertices`` (n, 3), ``indices`` (m, 3) into the vertices,
    optional per-vertex ``normals`` (n, 3) for smooth shading (flat shading
    without them), and ``material`` (m,) indices into ``materials`` or one int.
    Optional per-vertex ``uvs`` (n, 2): texture coordinates (Blender's UV map).
``textures``
    images (``Texture``): ``pixels`` (h, w, 4) uint8 or float32, RGBA, row 0
    at v = 0 (the bottom, as Blender stores them), and ``colorspace``
    ``"srgb"`` (sRGB-encoded colour), ``"non-color"`` (data) or ``"linear"``
    (scene-linear Rec. 709).
``materials`` (dicts, each a few floats; materials.py is the registry)
    ``{"type": "diffuse", "color": rgb}``
    ``{"type": "lerp", "color": rgb, "smoothness": s}`` the paper's sampler
    ``{"type": "ggx", "color": rgb, "roughness": r}`` Blender's Glossy BSDF
    (alpha = r^2, no Fresnel); ``"multiscatter": True`` its Multiscatter GGX
    (Cycles' energy compensation; default False: single scattering)
    ``{"type": "dielectric", "color": base, "roughness": r, "ior": 1.5,
    "specular_ior_level": 0.5, "specular_tint": rgb, "multiscatter": True}`` the
    Principled BSDF at Metallic 0: its specular layer over the diffuse base colour,
    and ``{"type": "metal", "color": base, "roughness": r, "specular_tint": rgb,
    "multiscatter": True}`` at Metallic 1 (F82-Tint); a ``mix`` of the two by
    Metallic is Principled's metallic split. ``"smoothness": s`` renders their
    specular lobe with the Fast Lerp lobe at s instead of GGX.
    ``{"type": "emission", "color": rgb, "strength": k}`` emitted radiance
    colour * k in W / (m^2 sr), as Cycles' Emission shader on a mesh
    (two-sided); it does not reflect.
    ``{"type": "measured", "brdf": merl.MerlBRDF or a MERL file's path, "color":
    rgb (default white)}`` a measured BRDF (fastlerp_kernel.merl) times the
    colour, importance-sampled from its tables (measured.h); a scene file keeps
    the file's absolute path, so a table made in memory is written first.
    Any material may add ``"emission": rgb``, radiance emitted on both sides
    on top of its reflection; a top-level one may add ``"emission_color"``, a
    texture input whose colour multiplies its emission at each point (a textured
    Emission Color; next-event estimation reads it at the sampled point).
    ``color``, ``smoothness`` and ``roughness`` may instead be a texture
    input ``{"texture": index into textures, "channel": "rgb" | "r" | "g" |
    "b" | "a" (rgb: the colour, or its luminance for a scalar), "interpolation":
    "linear" | "closest", "extension": "repeat" | "extend" | "clip",
    "mapping": 2x4 rows giving (u', v') = M (u, v, 0, 1), "factor": rgb for a
    colour, a number for a scalar (default 1)}``, as Blender's Image Texture node
    behind a Mapping node and before a Multiply node (the value times the factor).
    ``"normal_map"``: a texture input with a ``"strength"`` (default 1): a
    tangent-space normal map as Blender's Normal Map node, the tangent from the
    mesh's uvs (per triangle: dp/du).
    ``{"type": "mix", "factor": f (or a texture input), "a": material, "b":
    material}`` is Blender's Mix Shader, (1 - f) a + f b, and ``{"type": "add",
    "a", "b"}`` its Add Shader, nested to any depth up to 32; the kernel picks one
    leaf per path vertex (unbiased). A textured factor may not mix emitters.
``lights`` (dicts; ``color`` rgb multiplies the power; ``visible_camera``
    (default False, as Blender) lets camera rays see the light; lights never
    cast shadows on each other and are transparent to rays, as in Cycles)
    ``{"type": "point", "position", "power" W, "radius" m, "soft_falloff"}``:
    radiant intensity power / (4 pi) W/sr per unit colour, as Cycles; with a
    radius, radiance power / (4 pi^2 r^2) on a disk of radius r facing the
    shaded point (``soft_falloff`` True, Blender's default) or on a sphere.
    ``{"type": "spot", "position", "direction", "power", "radius",
    "spot_size" rad (full cone angle), "spot_blend" [0, 1]}``: a point light
    masked by Cycles' smoothstep cone.
    ``{"type": "sun", "direction" (the way the light travels), "strength" W/m^2
    (irradiance at normal incidence), "angle" rad (angular diameter)}``.
    ``{"type": "area", "matrix" 4x4 light-to-world (light along -z of the
    light), "power" W, "shape": "SQUARE" | "RECTANGLE" | "DISK" | "ELLIPSE",
    "size_x", "size_y" m}``: one-sided, Lambertian, radiance
    power / (pi * area) per unit colour, as Cycles (spread 180 degrees).
``world``
    ``{"color": rgb, "strength": k}``: constant background radiance colour * k;
    with ``"texture"`` (an index into textures) and ``"rotation"`` (rad about
    +z) an equirectangular environment map times k, as Blender's Environment
    Texture (Mapping's Z rotation) into a Background, light-sampled by a
    luminance x sin(theta) table.
``camera``
    ``{"type": "perspective" | "orthographic", "matrix": 4x4 camera-to-world
    (Blender's camera: looks down -z, +y up), "lens" mm, "sensor_width" mm,
    "sensor_height" mm, "sensor_fit": "AUTO" | "HORIZONTAL" | "VERTICAL",
    "shift_x", "shift_y" (fractions of the larger image side, as Blender),
    "ortho_scale", "clip_start", "clip_end", and the thin lens of depth of field:
    "aperture_radius" m (0: a pinhole), "focus_distance" m along the view axis,
    "aperture_blades" (0: a disk), "aperture_rotation" rad, "aperture_ratio"
    (anamorphic), as Cycles samples them}``.
``film``
    ``{"width", "height", "border": [xmin, ymin, xmax, ymax]}`` in [0, 1] with
    y up from the bottom (Blender's render border).

Images come back with row 0 at the top.

A scene is saved as one ``.npz`` file (``Scene.save``): the arrays of the meshes
and textures plus a JSON document (key ``scene.json``) holding everything else and the
format version. ``Scene.load`` checks every field and raises ``ValueError``
naming the problem for a corrupt, truncated or inconsistent file.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np

from . import scene_file
from ._checks import FLOAT32_MAX, choice, direction, integer, matrix4, real, rgb, text, vec3

FORMAT = "fastlerp-scene"
FORMAT_VERSION = 2  # 2: textures and mesh uvs; version 1 files still load
READABLE_VERSIONS = (1, 2)
COLORSPACES = ("srgb", "non-color", "linear")
MAX_TEXTURES = 1 << 16
MAX_TEXTURE_SIDE = 32768

LIGHT_TYPES = ("point", "spot", "sun", "area")
AREA_SHAPES = ("SQUARE", "RECTANGLE", "DISK", "ELLIPSE")
SENSOR_FITS = ("AUTO", "HORIZONTAL", "VERTICAL")
# Limits, checked before anything is allocated (README "Limits").
MAX_RESOLUTION = 65536  # pixels along one side of the film
MAX_PIXELS = 1 << 25  # pixels of the film: 8K UHD (7680 x 4320) fits
FILM_BYTES_PER_PIXEL = 200  # measured peak of render() with every pass: accumulators, result
MAX_TRIANGLES = 1 << 24  # triangles of the whole scene; about 250 bytes each (measured peak)
MAX_VERTICES = 1 << 25  # vertices of the whole scene
MAX_MATERIALS = 1 << 24  # the kernel's material index has 24 bits
MAX_LIGHTS = 1 << 16


@dataclass
class Mesh:
    """One triangle mesh in world space."""

    vertices: np.ndarray
    indices: np.ndarray
    material: np.ndarray
    normals: np.ndarray | None = None
    name: str = ""
    uvs: np.ndarray | None = None


@dataclass
class Texture:
    """One image: (h, w, 4) uint8 or float32 RGBA, row 0 at v = 0."""

    pixels: np.ndarray
    colorspace: str = "srgb"
    name: str = ""


@dataclass
class Scene:
    meshes: list[Mesh] = field(default_factory=list)
    textures: list[Texture] = field(default_factory=list)
    materials: list[dict] = field(default_factory=list)
    lights: list[dict] = field(default_factory=list)
    world: dict = field(default_factory=lambda: {"color": [0.0, 0.0, 0.0], "strength": 1.0})
    camera: dict = field(default_factory=dict)
    film: dict = field(default_factory=lambda: {"width": 64, "height": 64})

    # ---- building ---------------------------------------------------------

    def add_material(self, material: dict) -> int:
        """Append a material (checked now) and return its index."""
        self.materials.append(check_material(f"materials[{len(self.materials)}]", material))
        return len(self.materials) - 1

    def add_light(self, light: dict) -> int:
        self.lights.append(check_light(f"lights[{len(self.lights)}]", light))
        return len(self.lights) - 1

    def add_texture(self, pixels, colorspace: str = "srgb", name: str = "") -> int:
        """Append an image (checked now) and return its index."""
        where = f"textures[{len(self.textures)}]"
        self.textures.append(check_texture(where, Texture(pixels, colorspace, name)))
        return len(self.textures) - 1

    def add_mesh(
        self, vertices, indices, material=0, normals=None, name: str = "", uvs=None
    ) -> int:
        """Append a mesh; ``material`` is one index or one per triangle."""
        mesh = Mesh(vertices, indices, material, normals, name, uvs)
        self.meshes.append(check_mesh(f"meshes[{len(self.meshes)}]", mesh))
        return len(self.meshes) - 1

    def set_camera(self, **camera) -> None:
        self.camera = check_camera(camera)

    def set_film(self, width: int, height: int, border=(0.0, 0.0, 1.0, 1.0)) -> None:
        self.film = check_film({"width": width, "height": height, "border": list(border)})

    def set_world(self, color, strength: float = 1.0, texture=None, rotation=0.0) -> None:
        """A constant world of colour x strength, or with ``texture`` (an index into
        textures) an equirectangular environment map times strength, rotated by
        ``rotation`` rad about +z (the Mapping node's Z rotation)."""
        self.world = check_world(
            {"color": color, "strength": strength, "texture": texture, "rotation": rotation}
        )

    # ---- checking ---------------------------------------------------------

    def validate(self) -> Scene:
        """Check every field; return a checked deep copy (ValueError names the fault)."""
        out = Scene()
        out.materials = [
            check_material(f"materials[{i}]", m)
            for i, m in enumerate(_items("materials", self.materials, MAX_MATERIALS))
        ]
        out.lights = [
            check_light(f"lights[{i}]", li)
            for i, li in enumerate(_items("lights", self.lights, MAX_LIGHTS))
        ]
        out.world = check_world(self.world)
        out.camera = check_camera(self.camera)
        out.film = check_film(self.film)
        out.meshes = check_meshes(self.meshes, len(out.materials))
        out.textures = [
            check_texture(f"textures[{i}]", t)
            for i, t in enumerate(_items("textures", self.textures, MAX_TEXTURES))
        ]
        if "texture" in out.world and out.world["texture"] >= len(out.textures):
            raise ValueError(
                f"world.texture: texture {out.world['texture']} out of range "
                f"(the scene has {len(out.textures)} textures)"
            )
        from .materials import textures_of

        for i, m in enumerate(out.materials):
            for value in textures_of(m):
                if value["texture"] >= len(out.textures):
                    raise ValueError(
                        f"materials[{i}]: texture {value['texture']} out of range "
                        f"(the scene has {len(out.textures)} textures)"
                    )
        return out

    # ---- files ------------------------------------------------------------

    def to_json(self) -> dict:
        from . import materials

        doc = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "materials": [materials.material_json(m) for m in self.materials],
            "lights": self.lights,
            "world": self.world,
            "camera": self.camera,
            "film": self.film,
            "meshes": [
                {"name": m.name, "has_normals": m.normals is not None, "has_uvs": m.uvs is not None}
                for m in self.meshes
            ],
            "textures": [
                {"name": t.name, "colorspace": t.colorspace, "width": int(np.shape(t.pixels)[1])}
                for t in self.textures
            ],
        }
        return copy.deepcopy(doc)

    def save(self, path) -> None:
        """Write the scene to one ``.npz`` file (validated first)."""
        checked = self.validate()
        arrays = {}
        for i, m in enumerate(checked.meshes):
            arrays[f"mesh{i}.vertices"] = m.vertices
            arrays[f"mesh{i}.indices"] = m.indices
            arrays[f"mesh{i}.material"] = m.material
            if m.normals is not None:
                arrays[f"mesh{i}.normals"] = m.normals
            if m.uvs is not None:
                arrays[f"mesh{i}.uvs"] = m.uvs
        for i, t in enumerate(checked.textures):
            arrays[f"texture{i}.pixels"] = t.pixels.reshape(-1, 4)  # the file's arrays are 2-d
        scene_file.write(path, checked.to_json(), arrays)

    @staticmethod
    def load(path) -> Scene:
        """Read a scene written by ``save``; ValueError naming the file and the field."""
        where = repr(str(path))
        doc, arrays = scene_file.read(path)
        if doc.get("format") != FORMAT:
            raise ValueError(f"{where}: not a {FORMAT} document")
        if doc.get("version") not in READABLE_VERSIONS:
            raise ValueError(
                f"{where}: format version {str(doc.get('version'))[:40]}, "
                f"this kernel reads versions {', '.join(map(str, READABLE_VERSIONS))}"
            )
        scene = Scene()
        try:
            for key in ("materials", "lights", "world", "camera", "film", "meshes"):
                if key not in doc:
                    raise ValueError(f"{key} is missing")
            scene.materials = _items("materials", doc["materials"], MAX_MATERIALS)
            scene.lights = _items("lights", doc["lights"], MAX_LIGHTS)
            scene.world, scene.camera, scene.film = doc["world"], doc["camera"], doc["film"]
            for i, meta in enumerate(_items("meshes", doc["meshes"], len(arrays))):
                scene.meshes.append(_mesh_of_file(f"meshes[{i}]", i, meta, arrays))
            for i, meta in enumerate(_items("textures", doc.get("textures", []), len(arrays))):
                scene.textures.append(_texture_of_file(f"textures[{i}]", i, meta, arrays))
            return scene.validate()
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None


def _mesh_of_file(where: str, i: int, meta, arrays: dict) -> Mesh:
    if not isinstance(meta, dict):
        raise ValueError(f"{where} must be an object, got {type(meta).__name__}")
    has_normals = meta.get("has_normals", False)
    if not isinstance(has_normals, bool):
        raise ValueError(f"{where}.has_normals must be true or false, got {has_normals!r}"[:200])
    has_uvs = meta.get("has_uvs", False)
    if not isinstance(has_uvs, bool):
        raise ValueError(f"{where}.has_uvs must be true or false, got {has_uvs!r}"[:200])
    parts = ["vertices", "indices", "material"] + (["normals"] if has_normals else [])
    parts += ["uvs"] if has_uvs else []
    for part in parts:
        if f"mesh{i}.{part}" not in arrays:
            raise ValueError(f"{where}: the file has no member mesh{i}.{part}.npy")
    get = lambda part: arrays.get(f"mesh{i}.{part}")  # noqa: E731
    name = meta.get("name", "")
    return Mesh(get("vertices"), get("indices"), get("material"), get("normals"), name, get("uvs"))


def _texture_of_file(where: str, i: int, meta, arrays: dict) -> Texture:
    if not isinstance(meta, dict):
        raise ValueError(f"{where} must be an object, got {type(meta).__name__}")
    if f"texture{i}.pixels" not in arrays:
        raise ValueError(f"{where}: the file has no member texture{i}.pixels.npy")
    px = arrays[f"texture{i}.pixels"]
    width = integer(f"{where}.width", meta.get("width"), 1, MAX_TEXTURE_SIDE)
    if px.ndim != 2 or px.shape[1] != 4 or len(px) % width:
        raise ValueError(f"{where}: pixels of shape {px.shape} are not rows of {width} RGBA texels")
    pixels = px.reshape(len(px) // width, width, 4)
    return Texture(pixels, meta.get("colorspace"), meta.get("name", ""))


# ---- field checks ------------------------------------------------------------


def _items(where: str, value, limit: int) -> list:
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"{where} must be a list, got {type(value).__name__}")
    if len(value) > limit:
        raise ValueError(f"{where}: {len(value)} entries exceed the limit of {limit}")
    return list(value)


def _within_float32(where: str, extent) -> None:
    """Refuse a light or camera reaching beyond the float32 range the kernel computes in."""
    if not np.all(np.asarray(extent) <= FLOAT32_MAX):
        raise ValueError(
            f"{where} places it beyond the float32 range (|x| <= {FLOAT32_MAX:.4g}) "
            "the kernel computes in"
        )


def _flag(where: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{where} must be True or False, got {type(value).__name__}")
    return bool(value)


def _name(where: str, d: dict, out: dict) -> None:
    if "name" in d:
        out["name"] = text(f"{where}.name", d["name"])


def check_material(where: str, m: dict) -> dict:
    """materials.py's check (its registry is the one list of material kinds)."""
    from .materials import check_material as check

    return check(where, m)


def check_light(where: str, li: dict) -> dict:
    if not isinstance(li, dict):
        raise ValueError(f"{where} must be a dict, got {type(li).__name__}")
    kind = choice(f"{where}.type", li.get("type"), LIGHT_TYPES)
    out = {"type": kind, "color": rgb(where, li.get("color", [1.0, 1.0, 1.0]))}
    _name(where, li, out)
    out["visible_camera"] = _flag(f"{where}.visible_camera", li.get("visible_camera", False))
    if kind in ("point", "spot"):
        out["soft_falloff"] = _flag(f"{where}.soft_falloff", li.get("soft_falloff", True))
        out["position"] = _in_float32(
            f"{where}.position", vec3(f"{where}.position", li.get("position"))
        )
        out["power"] = real(f"{where}.power", li.get("power", 1000.0), 0.0)
        out["radius"] = real(f"{where}.radius", li.get("radius", 0.1), 0.0)
        _within_float32(f"{where}.position", np.abs(out["position"]) + out["radius"])
    if kind == "spot":
        out["direction"] = direction(f"{where}.direction", li.get("direction"))
        out["spot_size"] = real(
            f"{where}.spot_size", li.get("spot_size", math.radians(45)), 0.0, math.pi, True
        )
        out["spot_blend"] = real(f"{where}.spot_blend", li.get("spot_blend", 0.15), 0.0, 1.0)
    if kind == "sun":
        out["direction"] = direction(f"{where}.direction", li.get("direction"))
        out["strength"] = real(f"{where}.strength", li.get("strength", 1.0), 0.0)
        out["angle"] = real(f"{where}.angle", li.get("angle", math.radians(0.526)), 0.0, math.pi)
    if kind == "area":
        out["matrix"] = _in_float32(f"{where}.matrix", matrix4(f"{where}.matrix", li.get("matrix")))
        out["power"] = real(f"{where}.power", li.get("power", 1000.0), 0.0)
        out["shape"] = choice(f"{where}.shape", li.get("shape", "SQUARE"), AREA_SHAPES)
        out["size_x"] = real(f"{where}.size_x", li.get("size_x", 1.0), 0.0, lo_open=True)
        size_y = li.get("size_y", li.get("size_x", 1.0))
        if out["shape"] in ("SQUARE", "DISK"):
            size_y = out["size_x"]
        out["size_y"] = real(f"{where}.size_y", size_y, 0.0, lo_open=True)
        m = np.asarray(out["matrix"])
        reach = np.abs(m[:3, 0]) * out["size_x"] + np.abs(m[:3, 1]) * out["size_y"]
        _within_float32(f"{where}.matrix", np.abs(m[:3, 3]) + 0.5 * reach)
    return out


def _in_float32(where: str, value):
    """``value`` (nested lists of numbers) when float32, which the kernel computes in,
    holds every entry; a light beyond it would poison the light tree's bounds."""
    if np.any(np.abs(np.asarray(value, np.float64)) > FLOAT32_MAX):
        raise ValueError(f"{where} lies beyond the float32 range (|x| <= {FLOAT32_MAX:.4g})")
    return value


def check_world(w: dict) -> dict:
    if not isinstance(w, dict):
        raise ValueError(f"world must be a dict, got {type(w).__name__}")
    out = {
        "color": rgb("world", w.get("color", [0.0, 0.0, 0.0])),
        "strength": real("world.strength", w.get("strength", 1.0), 0.0),
    }
    if w.get("texture") is not None:  # an environment map (range checked by Scene.validate)
        out["texture"] = integer("world.texture", w["texture"], 0, MAX_TEXTURES - 1)
        out["rotation"] = real("world.rotation", w.get("rotation", 0.0))
    return out


def check_camera(c: dict) -> dict:
    if not isinstance(c, dict):
        raise ValueError(f"camera must be a dict, got {type(c).__name__}")
    if not c:
        raise ValueError("camera is missing: the scene needs a camera")
    kind = choice("camera.type", c.get("type", "perspective"), ("perspective", "orthographic"))
    matrix = matrix4("camera.matrix", c.get("matrix"))
    _within_float32("camera.matrix", np.abs(np.asarray(matrix)[:3, 3]))
    return {
        "type": kind,
        "matrix": matrix,
        "lens": real("camera.lens", c.get("lens", 50.0), 0.0, lo_open=True),
        "sensor_width": real("camera.sensor_width", c.get("sensor_width", 36.0), 0.0, lo_open=True),
        "sensor_height": real(
            "camera.sensor_height", c.get("sensor_height", 24.0), 0.0, lo_open=True
        ),
        "sensor_fit": choice("camera.sensor_fit", c.get("sensor_fit", "AUTO"), SENSOR_FITS),
        "shift_x": real("camera.shift_x", c.get("shift_x", 0.0)),
        "shift_y": real("camera.shift_y", c.get("shift_y", 0.0)),
        "ortho_scale": real("camera.ortho_scale", c.get("ortho_scale", 6.0), 0.0, lo_open=True),
        "clip_start": real("camera.clip_start", c.get("clip_start", 0.0), 0.0),
        "clip_end": real("camera.clip_end", c.get("clip_end", 1e30), 0.0, lo_open=True),
        **check_aperture(c),
    }


def check_aperture(c: dict) -> dict:
    """The thin lens of a camera (Cycles'): radius 0 is a pinhole."""
    blades = integer("camera.aperture_blades", c.get("aperture_blades", 0), 0, 1 << 16)
    if blades < 3:
        blades = 0  # Blender: fewer than 3 blades is a disk
    radius = real("camera.aperture_radius", c.get("aperture_radius", 0.0), 0.0)
    focus = real("camera.focus_distance", c.get("focus_distance", 10.0), 0.0)
    if radius > 0 and not focus > 0:
        raise ValueError("camera.focus_distance must be positive with an aperture")
    return {
        "aperture_radius": radius,
        "focus_distance": focus,
        "aperture_blades": blades,
        "aperture_rotation": real("camera.aperture_rotation", c.get("aperture_rotation", 0.0)),
        "aperture_ratio": real(
            "camera.aperture_ratio", c.get("aperture_ratio", 1.0), 0.0, lo_open=True
        ),
    }


def check_film(f: dict) -> dict:
    if not isinstance(f, dict):
        raise ValueError(f"film must be a dict, got {type(f).__name__}")
    out = {
        key: integer(f"film.{key}", f.get(key), 1, MAX_RESOLUTION) for key in ("width", "height")
    }
    if out["width"] * out["height"] > MAX_PIXELS:
        raise ValueError(
            f"film: {out['width']}x{out['height']} exceeds the limit of {MAX_PIXELS} pixels "
            f"({FILM_BYTES_PER_PIXEL} bytes each while rendering)"
        )
    border = f.get("border", [0.0, 0.0, 1.0, 1.0])
    if not isinstance(border, (list, tuple)) or len(border) != 4:
        raise ValueError(f"film.border must be [xmin, ymin, xmax, ymax], got {border!r}"[:200])
    b = [real(f"film.border[{i}]", x, 0.0, 1.0) for i, x in enumerate(border)]
    if not (b[0] < b[2] and b[1] < b[3]):
        raise ValueError(f"film.border must be [xmin, ymin, xmax, ymax] with min < max, got {b}")
    out["border"] = b
    return out


def _array(label: str, what: str, value) -> np.ndarray:
    try:
        return np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:  # ragged nested lists
        raise ValueError(f"{label}: {what} is not an array ({exc})") from None


def _integer_array(label: str, what: str, value, width: int | None) -> np.ndarray:
    """An integer array of shape (m, width), or (m,) when ``width`` is None."""
    arr = _array(label, what, value)
    ndim = 1 if width is None else 2
    if arr.dtype.kind not in "iu" or arr.ndim != ndim or (width and arr.shape[1] != width):
        shape = "(m,)" if width is None else f"(m, {width})"
        raise ValueError(
            f"{label}: {what} must be an integer {shape} array, got {arr.dtype} {arr.shape}"
        )
    return arr


_SINGULAR = {"vertices": "vertex", "normals": "normal"}


def _coordinates(label: str, what: str, value, rows: int | None = None) -> np.ndarray:
    """A real (n, 3) array that float32 holds (every value finite and within FLOAT32_MAX)."""
    v = _array(label, what, value)
    if (
        v.dtype.kind not in "fiu"
        or v.ndim != 2
        or v.shape[1] != 3
        or (rows is not None and len(v) != rows)
    ):
        want = "(n, 3)" if rows is None else f"({rows}, 3), one per vertex"
        raise ValueError(f"{label}: {what} must be a real {want} array, got {v.dtype} {v.shape}")
    if v.dtype.kind == "f" and not np.all(np.isfinite(v)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(v), axis=1))[0])
        raise ValueError(f"{label}: {_SINGULAR[what]} {bad} is not finite ({v[bad].tolist()})")
    big = np.abs(v.astype(np.float64)) > FLOAT32_MAX
    if np.any(big):
        bad = int(np.flatnonzero(np.any(big, axis=1))[0])
        raise ValueError(
            f"{label}: {_SINGULAR[what]} {bad} ({v[bad].tolist()}) lies beyond the float32 range "
            f"(|x| <= {FLOAT32_MAX:.4g}) the kernel computes in"
        )
    return np.ascontiguousarray(v, np.float32)


def check_mesh(where: str, mesh: Mesh) -> Mesh:
    if not isinstance(mesh, Mesh):
        raise ValueError(f"{where} must be a Mesh, got {type(mesh).__name__}")
    text(f"{where}: name", mesh.name)
    label = f"{where} ({mesh.name!r})" if mesh.name else where
    v = _coordinates(label, "vertices", mesh.vertices)
    idx = _integer_array(label, "indices", mesh.indices, 3)
    if len(v) > MAX_VERTICES or len(idx) > MAX_TRIANGLES:
        raise ValueError(
            f"{label}: {len(v)} vertices and {len(idx)} triangles exceed the limits "
            f"({MAX_VERTICES} vertices, {MAX_TRIANGLES} triangles)"
        )
    if idx.size and (idx.min() < 0 or idx.max() >= len(v)):
        raise ValueError(
            f"{label}: index {int(idx.max() if idx.max() >= len(v) else idx.min())} out of range "
            f"for {len(v)} vertices"
        )
    idx = idx.astype(np.uint32)
    mat = np.asarray(mesh.material)
    if mat.ndim == 0 and mat.dtype.kind in "iu":
        mat = np.full(len(idx), int(mat))
    mat = _integer_array(label, "material (one index per triangle)", mat, None)
    if mat.shape != (len(idx),):
        raise ValueError(f"{label}: material must be one integer per triangle, got {mat.shape}")
    if mat.size and mat.min() < 0:
        raise ValueError(f"{label}: negative material index {int(mat.min())}")
    mat = mat.astype(np.uint32)
    normals = None
    if mesh.normals is not None:
        normals = _coordinates(label, "normals", mesh.normals, len(v))
    uvs = None
    if mesh.uvs is not None:
        uv = _array(label, "uvs", mesh.uvs)
        if uv.dtype.kind not in "fiu" or uv.shape != (len(v), 2):
            raise ValueError(f"{label}: uvs must be one 2-vector per vertex, got {uv.shape}")
        uvs = np.ascontiguousarray(uv, np.float32)
        if not np.all(np.isfinite(uvs)):
            raise ValueError(f"{label}: uvs are not finite")
    return Mesh(v, np.ascontiguousarray(idx), mat, normals, mesh.name, uvs)


def check_texture(where: str, tex: Texture) -> Texture:
    """A checked image: (h, w, 4) uint8 or finite float32 pixels, a known colour space."""
    if not isinstance(tex, Texture):
        raise ValueError(f"{where} must be a Texture, got {type(tex).__name__}")
    text(f"{where}: name", tex.name)
    label = f"{where} ({tex.name!r})" if tex.name else where
    px = _array(label, "pixels", tex.pixels)
    if px.ndim != 3 or px.shape[2] != 4 or px.dtype.kind not in "uf":
        raise ValueError(f"{label}: pixels must be an (h, w, 4) array, got {px.dtype} {px.shape}")
    if px.shape[0] == 0 or px.shape[1] == 0:
        raise ValueError(f"{label}: the image is empty ({px.shape[1]}x{px.shape[0]})")
    if max(px.shape[:2]) > MAX_TEXTURE_SIDE:
        raise ValueError(
            f"{label}: {px.shape[1]}x{px.shape[0]} exceeds {MAX_TEXTURE_SIDE} pixels a side"
        )
    if px.dtype != np.uint8:
        px = px.astype(np.float32)
        if not np.all(np.isfinite(px)):
            raise ValueError(f"{label}: the image has non-finite (NaN or infinite) pixels")
    colorspace = choice(f"{label}.colorspace", tex.colorspace, COLORSPACES)
    return Texture(np.ascontiguousarray(px), colorspace, tex.name)


def check_meshes(meshes, material_count: int) -> list[Mesh]:
    """Every mesh checked, the material indices within ``material_count``, the total within
    MAX_TRIANGLES and MAX_VERTICES."""
    if not isinstance(meshes, list):
        raise ValueError(f"meshes must be a list, got {type(meshes).__name__}")
    out = [check_mesh(f"meshes[{i}]", m) for i, m in enumerate(meshes)]
    for i, mesh in enumerate(out):
        if mesh.material.size and int(mesh.material.max()) >= material_count:
            raise ValueError(
                f"meshes[{i}] ({mesh.name!r}): material index {int(mesh.material.max())} "
                f"out of range (the scene has {material_count} materials)"
            )
    triangles = sum(len(m.indices) for m in out)
    vertices = sum(len(m.vertices) for m in out)
    if triangles > MAX_TRIANGLES or vertices > MAX_VERTICES:
        raise ValueError(
            f"meshes: {triangles} triangles and {vertices} vertices in all exceed the limits "
            f"({MAX_TRIANGLES} triangles, {MAX_VERTICES} vertices)"
        )
    return out
