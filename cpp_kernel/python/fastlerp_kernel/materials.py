"""The material registry of the Python side: one table for checking and packing.

Each kind of ``KINDS`` is a kind of materials.h (its id comes from there,
``_core.MATERIAL_KINDS``; an import-time check keeps the two lists equal).
A row names the kind's parameters with their defaults and ranges, and how
they pack into the Material struct's ``param`` and ``emission``. scene.py
checks with ``check_material``, render.py packs with ``pack_materials``.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import _core, merl
from ._checks import choice, rgb, text
from ._checks import real as number
from .layout import dtype


@dataclass(frozen=True)
class Kind:
    """A material kind: its parameters (key: (default, lo, hi)), packing and
    whether its colour and its parameter may be textures; ``constants`` are
    parameters that are never textures (key: a check of the value or of the
    default when the key is missing), ``fields`` packs them into the struct."""

    params: dict = field(default_factory=dict)
    param: Callable[[dict], float] = lambda m: 0.0  # the struct's param
    emission: Callable[[dict], list] | None = None  # replaces the "emission" key
    textured: bool = True  # color and the param may be texture inputs
    children: bool = False  # a node over the materials "a" and "b" (no colour)
    constants: dict = field(default_factory=dict)
    fields: Callable[[dict], dict] = lambda m: {}  # Material struct fields of the constants
    brdf: bool = False  # a measured BRDF ("brdf": a merl.MerlBRDF or a MERL file's path)


FLAG_MULTISCATTER, FLAG_LERP = 1, 2  # materials.h FL_MATERIAL_FLAG_*


def _flag(where, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{where} must be true or false, got {value!r}")
    return bool(value)


def _smoothness_or_none(where, value):
    """None: the specular lobe is GGX; a number in [0, 1]: the Fast Lerp lobe at that s."""
    return None if value is None else number(where, value, 0.0, 1.0)


def _specular_fields(m: dict) -> dict:
    """flags and smoothness of a kind with a specular lobe (ggx, dielectric, metal)."""
    flags = FLAG_MULTISCATTER if m.get("multiscatter") else 0
    s = m.get("smoothness")
    if s is not None:
        flags |= FLAG_LERP
    return {"flags": flags, "smoothness": 0.0 if s is None else s}


def principled_eta_f0(ior: float, level: float) -> tuple[float, float]:
    """(eta, F0) of Principled's specular layer from IOR and Specular IOR Level, as
    Cycles' svm_node_closure_bsdf: F0 scaled by 2 level, eta refitted to it."""
    f32 = np.float32
    ior = max(f32(ior), f32(1e-5))
    eta, f0 = ior, f32(((ior - 1) / (ior + 1)) ** 2)
    if level != 0.5:
        f0 = f32(f0 * f32(2.0 * level))
        r = np.sqrt(np.clip(f0, f32(0.0), f32(0.99)))
        eta = f32((1 + r) / (1 - r))
        if ior < 1:
            eta = f32(1) / eta
    return float(eta), float(f0)


def _dielectric_fields(m: dict) -> dict:
    eta, f0 = principled_eta_f0(m["ior"], m["specular_ior_level"])
    tint = [min(max(f0 * t, 0.0), 1.0) for t in m["specular_tint"]]
    return {"tint": tint, "ior": eta, **_specular_fields(m)}


def _metal_fields(m: dict) -> dict:
    return {"tint": [min(t, 1.0) for t in m["specular_tint"]], **_specular_fields(m)}


_SPECULAR_CONSTANTS = {
    "multiscatter": lambda where, v=True: _flag(where, v),
    "smoothness": lambda where, v=None: _smoothness_or_none(where, v),
    "specular_tint": lambda where, v=(1.0, 1.0, 1.0): rgb(where, v),
}


KINDS = {
    "diffuse": Kind(),
    "lerp": Kind({"smoothness": (0.5, 0.0, 1.0)}, param=lambda m: m["smoothness"]),
    # the kernel squares it: alpha = roughness^2, as Blender's Glossy BSDF; multiscatter:
    # Cycles' Multiscatter GGX energy compensation (materials.h FL_MATERIAL_FLAG_MULTISCATTER)
    "ggx": Kind(
        {"roughness": (0.5, 0.0, 1.0)},
        param=lambda m: m["roughness"],
        constants={"multiscatter": lambda where, v=False: _flag(where, v)},
        fields=_specular_fields,
    ),
    "emission": Kind(
        {"strength": (1.0, 0.0, math.inf)},
        emission=lambda m: [c * m["strength"] for c in m["color"]],
        textured=False,
    ),
    # Mix Shader: (1 - factor) a + factor b; Add Shader: a + b (materials.h)
    "mix": Kind({"factor": (0.5, 0.0, 1.0)}, param=lambda m: m["factor"], children=True),
    "add": Kind(children=True),
    # a MERL table times the colour (measured.h); the colour may be a texture
    "measured": Kind(brdf=True),
    # The Principled BSDF's layers (principled.h): its specular layer (IOR, Specular IOR
    # Level, Specular Tint) over the diffuse base colour, and its metal (F82-Tint Fresnel,
    # the colour as F0); a mix of the two by Metallic is Principled's metallic split.
    "dielectric": Kind(
        {"roughness": (0.5, 0.0, 1.0)},
        param=lambda m: m["roughness"],
        constants={
            "ior": lambda where, v=1.5: number(where, v, 1e-5, 1e6),
            "specular_ior_level": lambda where, v=0.5: number(where, v, 0.0, 1e6),
            **_SPECULAR_CONSTANTS,
        },
        fields=_dielectric_fields,
    ),
    "metal": Kind(
        {"roughness": (0.5, 0.0, 1.0)},
        param=lambda m: m["roughness"],
        constants=_SPECULAR_CONSTANTS,
        fields=_metal_fields,
    ),
}
MAX_DEPTH = 32  # materials.h FL_MATERIAL_MAX_DEPTH
GGX_TABLE_WORDS = np.asarray(_core.GGX_TABLES, np.float32).view(np.uint32)  # ggx_tables.h
MATERIAL_TYPES = tuple(KINDS)
CHANNELS = {"r": 0, "g": 1, "b": 2, "a": 3, "rgb": 4}  # textures.h FL_CHANNEL_COLOR = 4
INTERPOLATIONS = ("linear", "closest")
EXTENSIONS = ("repeat", "extend", "clip")
FLAG_CLOSEST, FLAG_EXTEND, FLAG_CLIP = 1, 2, 4  # textures.h FL_TEXTURE_*
NO_TEXTURE = 0xFFFFFFFF
IDENTITY_MAPPING = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]
if set(KINDS) != set(_core.MATERIAL_KINDS):
    raise ImportError(
        f"materials.py {sorted(KINDS)} and materials.h {sorted(_core.MATERIAL_KINDS)} disagree"
    )


def check_texture_input(where: str, t: dict, default_channel: str, factor=None) -> dict:
    """A checked texture input (the texture index is checked by Scene.validate); its
    optional "factor" (a Multiply node after the image) is checked by ``factor``, None
    where the input takes none."""
    index = t.get("texture")
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"{where}.texture must be a texture index, got {index!r}")

    def choice(key, options, default):
        value = t.get(key, default)
        if value not in options:
            raise ValueError(f"{where}.{key} must be one of {', '.join(options)}, got {value!r}")
        return value

    mapping = np.asarray(t.get("mapping", IDENTITY_MAPPING), np.float64)
    if mapping.shape != (2, 4) or not np.all(np.isfinite(mapping)):
        raise ValueError(f"{where}.mapping must be 2x4 finite numbers")
    out = {
        "texture": int(index),
        "channel": choice("channel", tuple(CHANNELS), default_channel),
        "interpolation": choice("interpolation", INTERPOLATIONS, "linear"),
        "extension": choice("extension", EXTENSIONS, "repeat"),
        "mapping": mapping.tolist(),
    }
    if "factor" in t:
        if factor is None:
            raise ValueError(f"{where}.factor: this texture input takes no factor")
        out["factor"] = factor(f"{where}.factor", t["factor"])
    return out


def _input(where, value, kind: Kind, check, default_channel, factor=None):
    if isinstance(value, dict):
        if not kind.textured:
            raise ValueError(f"{where}: this material kind takes no texture here")
        return check_texture_input(where, value, default_channel, factor)
    return check(value)


def check_material(where: str, m: dict, depth: int = 0) -> dict:
    """A checked copy of material ``m`` with its defaults (ValueError names a fault)."""
    if not isinstance(m, dict):
        raise ValueError(f"{where} must be a dict, got {type(m).__name__}")
    kind = choice(f"{where}.type", m.get("type"), tuple(KINDS))
    row = KINDS[kind]
    out = {"type": kind}
    if "name" in m:
        out["name"] = text(f"{where}.name", m["name"])
    for key, (default, lo, hi) in row.params.items():
        here = f"{where}.{key}"
        check = functools.partial(number, here, lo=lo, hi=hi)
        out[key] = _input(here, m.get(key, default), row, check, "rgb", number)
    for key, check in row.constants.items():
        out[key] = check(f"{where}.{key}", m[key]) if key in m else check(f"{where}.{key}")
    if "emission_color" in m:  # an image whose colour multiplies the emission
        if depth > 0:
            raise ValueError(
                f"{where}.emission_color: a textured emission is supported on a top-level "
                f"material only, not inside a mix"
            )
        if not isinstance(m["emission_color"], dict):
            raise ValueError(f"{where}.emission_color must be a texture input dict")
        out["emission_color"] = check_texture_input(
            f"{where}.emission_color", m["emission_color"], "rgb"
        )
    if row.children:
        if depth >= MAX_DEPTH:
            raise ValueError(f"{where}: shader mixes nest deeper than {MAX_DEPTH}")
        for child in ("a", "b"):
            if child not in m:
                raise ValueError(f"{where}.{child}: a {kind} needs materials a and b")
            out[child] = check_material(f"{where}.{child}", m[child], depth + 1)
        if "emission" in m:  # emitted on top of the children's
            out["emission"] = rgb(f"{where}.emission", m["emission"])
        if isinstance(out.get("factor"), dict) and any(
            max(emission_of(out[c])) > 0 for c in ("a", "b")
        ):
            raise ValueError(
                f"{where}: a textured mix factor over an emitting shader is not supported"
            )
        if "emission_color" in out and any(max(emission_of(out[c])) > 0 for c in ("a", "b")):
            raise ValueError(f"{where}: a textured emission over emitting shaders is not supported")
        return out
    if row.brdf:
        out["brdf"] = merl.as_brdf(f"{where}.brdf", m.get("brdf"))
    color = m.get("color", [0.8, 0.8, 0.8] if not row.brdf else [1.0, 1.0, 1.0])
    out["color"] = _input(f"{where}.color", color, row, lambda v: rgb(where, v), "rgb", rgb)
    if "emission" in m:
        out["emission"] = rgb(f"{where}.emission", m["emission"])
    if "normal_map" in m:
        nm = m["normal_map"]
        if not isinstance(nm, dict):
            raise ValueError(f"{where}.normal_map must be a texture input dict")
        out["normal_map"] = _input(f"{where}.normal_map", nm, row, None, "rgb")
        out["normal_map"]["strength"] = number(
            f"{where}.normal_map.strength", nm.get("strength", 1.0), 0.0, 1e3
        )
    return out


def emission_of(m: dict) -> list:
    """The emitted radiance of a checked material: a mix's is its children's, mixed
    (the kernel never samples emission)."""
    kind = KINDS[m["type"]]
    own = m.get("emission", [0.0, 0.0, 0.0])
    if m["type"] == "add":
        return [
            o + x + y
            for o, x, y in zip(own, emission_of(m["a"]), emission_of(m["b"]), strict=False)
        ]
    if m["type"] == "mix":
        f = 0.5 if isinstance(m["factor"], dict) else m["factor"]  # no emitters then
        a, b = emission_of(m["a"]), emission_of(m["b"])
        return [o + (1 - f) * x + f * y for o, x, y in zip(own, a, b, strict=False)]
    if kind.emission:
        return kind.emission(m) if not isinstance(m["color"], dict) else [0.0] * 3
    return list(m.get("emission", [0.0, 0.0, 0.0]))


def textures_of(m: dict):
    """Every texture input of a checked material, its children's included."""
    for key, value in m.items():
        if key in ("a", "b"):
            yield from textures_of(value)
        elif isinstance(value, dict):
            yield value


def _texture_ref(t: dict) -> np.ndarray:
    ref = np.zeros((), dtype("TextureRef"))
    ref["map_u"], ref["map_v"] = t["mapping"]
    ref["image"] = t["texture"]
    ref["channel"] = CHANNELS[t["channel"]]
    flags = FLAG_CLOSEST if t["interpolation"] == "closest" else 0
    flags |= {"repeat": 0, "extend": FLAG_EXTEND, "clip": FLAG_CLIP}[t["extension"]]
    ref["flags"] = flags
    return ref


def measured_brdfs(materials: list[dict]) -> list:
    """The distinct measured BRDFs of checked materials (children included), in the
    order of their blocks in the measured pool."""
    found = {}

    def walk(m):
        if "brdf" in m:
            found.setdefault(id(m["brdf"]), m["brdf"])
        for child in ("a", "b"):
            if child in m:
                walk(m[child])

    for m in materials:
        walk(m)
    return list(found.values())


def pack_measured(materials: list[dict]) -> np.ndarray:
    """The measured pool (measured.h): the blocks of measured_brdfs, float32."""
    blocks = [b.block() for b in measured_brdfs(materials)]
    return np.concatenate(blocks) if blocks else np.zeros(0, np.float32)


def material_json(m: dict) -> dict:
    """A checked material as the scene file holds it: a measured BRDF by its file's
    absolute path (a table made in memory must be written with merl.write first)."""
    out = {k: material_json(v) if k in ("a", "b") else v for k, v in m.items()}
    if "brdf" in out and not isinstance(out["brdf"], str):
        if out["brdf"].path is None:
            raise ValueError(
                "a measured material whose BRDF was made in memory cannot be saved: "
                "write it with fastlerp_kernel.merl.write and give the file's path"
            )
        out["brdf"] = out["brdf"].path
    if isinstance(out.get("brdf"), str):
        out["brdf"] = os.path.abspath(out["brdf"])
    return out


def pack_materials(materials: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """The Material structs of checked materials (one grey diffuse for none; a mix's
    children follow the top-level materials) and the TextureRef structs their
    texture inputs index."""
    rows, refs = [], []
    blocks = {id(b): i for i, b in enumerate(measured_brdfs(materials))}

    def new_row() -> int:
        row = np.zeros((), dtype("Material"))
        row["color_tex"] = row["param_tex"] = row["normal_tex"] = row["emission_tex"] = NO_TEXTURE
        rows.append(row)
        return len(rows) - 1

    def texture(t: dict) -> int:
        refs.append(_texture_ref(t))
        return len(refs) - 1

    def fill(i: int, m: dict) -> None:
        kind = KINDS[m["type"]]
        row = rows[i]
        row["type"] = _core.MATERIAL_KINDS[m["type"]]
        row["emission"] = emission_of(m)
        for key in kind.params:
            if isinstance(m[key], dict):
                row["param_tex"] = texture(m[key])
                row["param"] = m[key].get("factor", 1.0)  # materials.h: texture x param
            else:
                row["param"] = kind.param(m)
        for name, value in kind.fields(m).items():
            row[name] = value
        if "emission_color" in m:
            row["emission_tex"] = texture(m["emission_color"])
        if kind.children:
            a, b = new_row(), new_row()
            row["child_a"], row["child_b"] = a, b
            fill(a, m["a"])
            fill(b, m["b"])
            return
        if "brdf" in m:
            row["table"] = blocks[id(m["brdf"])] * _core.MEASURED_FLOATS
        if isinstance(m["color"], dict):
            row["color_tex"] = texture(m["color"])
            row["color"] = m["color"].get("factor", [1.0, 1.0, 1.0])  # texture x color
        else:
            row["color"] = m["color"]
        if "normal_map" in m:
            row["normal_tex"] = texture(m["normal_map"])
            row["normal_strength"] = m["normal_map"]["strength"]

    for _ in range(max(1, len(materials))):
        new_row()
    if not materials:  # a scene without meshes still needs one entry
        rows[0]["color"] = 0.8
    for i, m in enumerate(materials):
        fill(i, m)
    ref_array = np.array(refs, dtype("TextureRef")) if refs else np.zeros(0, dtype("TextureRef"))
    return np.array(rows, dtype("Material")), ref_array


def pack_textures(textures: list, prefix=None) -> tuple[np.ndarray, np.ndarray]:
    """The TextureImage structs and the texel words of checked textures: RGBA8
    images one word a texel (sRGB ones decoded by the kernel after filtering,
    as Cycles), float images four words, converted to linear here; the words of
    ``prefix`` (the environment map's table, light/env.h) come first, after the GGX
    tables (ggx_tables.h), which the Vulkan shader reads from there."""
    images = np.zeros(len(textures), dtype("TextureImage"))
    chunks = [GGX_TABLE_WORDS] + ([] if prefix is None else [np.asarray(prefix, np.uint32)])
    offset = sum(c.size for c in chunks)
    for i, t in enumerate(textures):
        px = t.pixels
        h, w = px.shape[:2]
        images[i]["width"], images[i]["height"], images[i]["offset"] = w, h, offset
        if px.dtype == np.uint8:
            images[i]["format"] = 1 if t.colorspace == "srgb" else 0  # FL_TEXEL_RGBA8[_SRGB]
            words = np.ascontiguousarray(px).view("<u4").reshape(-1)
        else:
            images[i]["format"] = 2  # FL_TEXEL_RGBA32F
            f = px.astype(np.float32, copy=True)
            if t.colorspace == "srgb":
                c = f[..., :3]
                f[..., :3] = np.where(
                    c < 0.04045, np.maximum(c, 0) / 12.92, ((c + 0.055) / 1.055) ** 2.4
                )
            words = f.view("<u4").reshape(-1)
        chunks.append(words)
        offset += words.size
    if offset >= 1 << 32:
        raise ValueError(f"textures: {offset * 4 >> 20} MiB exceed the kernel's 16 GiB texel pool")
    texels = np.concatenate(chunks) if chunks else np.zeros(0, np.uint32)
    return images, np.ascontiguousarray(texels, np.uint32)
