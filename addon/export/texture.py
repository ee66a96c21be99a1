"""Image textures: the Image Texture node (behind Mapping, UV Map and Separate Color
nodes) feeding a material input, as a kernel texture input; each image loaded once.

What is read (README, "What is exported"):
- Image Texture: its image, Interpolation (Linear, Closest; Cubic and Smart are
  rendered Linear, with a warning), Extension (Repeat, Extend, Clip; Mirror is
  rendered Repeat, with a warning), Flat projection; its Color or Alpha output.
- The image's colour space: sRGB (bytes decoded by the kernel after filtering,
  as Cycles), Non-Color, Linear Rec.709; float images arrive in scene linear
  from Blender. Any other colour space is read as data, with a warning.
- Vector: unlinked (the mesh's active render UV map), a UV Map node, a Texture
  Coordinate node's UV, or a Mapping node (Point or Texture type: location,
  rotation, scale) in front of one of these.
- Separate Color (RGB mode) or Separate RGB between the image and the input: one
  channel.
- Multiply nodes between that and the input, as glTF's importer writes its colour,
  roughness and metallic factors: a Mix (Color) or MixRGB set to Multiply with the
  image on A (or on B at Factor 1) and a constant on the other side, a Math node set to
  Multiply by a constant; the texture input carries their product as its "factor". A
  Color Attribute (vertex colours) as the other side is not rendered (white), with a
  warning.
- A missing or empty image renders Blender's magenta with a warning naming the
  file; non-finite texels (NaN in an EXR) render black, with a warning.
"""

import numpy as np

from .diagnostics import Warnings, where
from .sockets import CONSTANT_NODES, linked_node

MAGENTA = np.array([[[255, 0, 255, 255]]], np.uint8)
INTERPOLATIONS = {"Linear": "linear", "Closest": "closest"}
EXTENSIONS = {"REPEAT": "repeat", "EXTEND": "extend", "CLIP": "clip"}
SEPARATE_IDNAMES = {"ShaderNodeSeparateColor", "ShaderNodeSeparateRGB"}
CHANNEL_OF_OUTPUT = {"Red": "r", "Green": "g", "Blue": "b", "R": "r", "G": "g", "B": "b"}
IDENTITY = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]
MIX_IDNAMES = {"ShaderNodeMix", "ShaderNodeMixRGB"}
ATTRIBUTE_IDNAMES = {"ShaderNodeVertexColor", "ShaderNodeAttribute"}


class TextureTable:
    """Kernel texture indices, each Blender image loaded once, on first use."""

    def __init__(self, scene, warnings: Warnings):
        self._scene = scene
        self._warnings = warnings
        self._index: dict[int, int] = {}
        self.bytes = 0  # texel memory of the images sent to the kernel

    def missing(self, here: str) -> int:
        """The magenta texture of a missing image."""
        if "missing" not in self._index:
            self._index["missing"] = self._scene.add_texture(MAGENTA, "non-color", "missing")
        return self._index["missing"]

    def index(self, image, here: str) -> int:
        key = image.original.as_pointer() if hasattr(image, "original") else image.as_pointer()
        found = self._index.get(key)
        if found is None:
            pixels, colorspace = load_image(image, here, self._warnings)
            found = self._scene.add_texture(pixels, colorspace, name=image.name)
            self.bytes += pixels.nbytes
            self._index[key] = found
        return found


def load_image(image, here: str, warnings: Warnings):
    """(pixels (h, w, 4) uint8 or float32, row 0 at the bottom, colour space) of an image."""
    label = f'image "{image.name}"'
    if image.filepath:
        label += f" ({image.filepath})"
    try:
        width, height = image.size
        has_data = width > 0 and height > 0 and image.has_data
    except (RuntimeError, ReferenceError):
        has_data = False
    if not has_data:
        warnings.add(f"{here}: {label} is missing or empty; renders magenta, as Cycles")
        return MAGENTA, "non-color"
    flat = np.empty(width * height * 4, np.float32)
    image.pixels.foreach_get(flat)
    pixels = flat.reshape(height, width, 4)
    name = image.colorspace_settings.name
    if image.is_float:
        if not np.all(np.isfinite(pixels)):
            bad = int((~np.isfinite(pixels)).any(axis=2).sum())
            warnings.add(f"{here}: {label} has {bad} non-finite (NaN or infinite) texel(s); "
                         f"they render black")  # fmt: skip
            pixels = np.where(np.isfinite(pixels), pixels, 0.0).astype(np.float32)
        # Blender holds float images in scene linear (data stays as it is).
        return np.ascontiguousarray(pixels), "non-color" if name == "Non-Color" else "linear"
    if name == "sRGB":
        colorspace = "srgb"
    elif name == "Non-Color":
        colorspace = "non-color"
    elif name in ("Linear Rec.709", "Linear"):
        colorspace = "linear"
    else:
        warnings.add(f"{here}: {label}: colour space {name!r} is not supported; read as data")
        colorspace = "non-color"
    return np.ascontiguousarray(np.round(pixels * 255.0).clip(0, 255).astype(np.uint8)), colorspace


def mapping_rows(node, warnings: Warnings, here: str):
    """The first two rows of a Mapping node's matrix on (u, v, 0, 1), as Cycles' POINT or
    TEXTURE mapping; None when its inputs are linked (not evaluated)."""
    for name in ("Location", "Rotation", "Scale"):
        if name in node.inputs and node.inputs[name].is_linked:
            warnings.add(f"{here}: Mapping input {name!r} is linked; the mapping is not rendered")
            return None
    loc = np.asarray(node.inputs["Location"].default_value, np.float64)
    rot = np.asarray(node.inputs["Rotation"].default_value, np.float64)
    scale = np.asarray(node.inputs["Scale"].default_value, np.float64)
    cx, cy, cz = np.cos(rot)
    sx, sy, sz = np.sin(rot)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    r = rz @ ry @ rx  # Blender's Euler XYZ
    m = np.eye(4)
    if node.vector_type == "POINT":  # T R S
        m[:3, :3] = r @ np.diag(scale)
        m[:3, 3] = loc
    elif node.vector_type == "TEXTURE":  # the inverse: S^-1 R^-1 (p - T)
        if np.any(scale == 0):
            warnings.add(f"{here}: Mapping of type Texture with a zero scale; not rendered")
            return None
        inv = np.diag(1.0 / scale) @ r.T
        m[:3, :3] = inv
        m[:3, 3] = -inv @ loc
    else:
        warnings.add(f"{here}: Mapping of type {node.vector_type} is not rendered for UVs")
        return None
    return [m[0, [0, 1, 2, 3]].tolist(), m[1, [0, 1, 2, 3]].tolist()]


def _vector_source(node, warnings: Warnings, here: str):
    """(mapping rows, UV map name or None for the active one) of an Image Texture's
    Vector input."""
    mapping = IDENTITY
    feeder = linked_node(node.inputs["Vector"])
    if feeder is not None and feeder[0].bl_idname == "ShaderNodeMapping" and not feeder[0].mute:
        rows = mapping_rows(feeder[0], warnings, here)
        mapping = rows if rows is not None else IDENTITY
        feeder = linked_node(feeder[0].inputs["Vector"])
    if feeder is None:
        return mapping, None
    src, socket = feeder
    if src.bl_idname == "ShaderNodeUVMap":
        return mapping, src.uv_map or None
    if src.bl_idname == "ShaderNodeTexCoord" and socket.name == "UV":
        return mapping, None
    warnings.add(
        f'{here}: texture coordinates from "{src.name}" ({src.bl_label}) are not rendered; '
        f"the active UV map is used"
    )
    return mapping, None


def _constant(socket):
    """The constant value of an input socket (its own, or an RGB or Value node's), as
    three floats; None when something else feeds it."""
    feeder = linked_node(socket)
    if feeder is not None:
        if feeder[0].bl_idname not in CONSTANT_NODES or feeder[0].mute:
            return None
        socket = feeder[1]
    value = socket.default_value
    try:
        return np.array(list(value)[:3], np.float64)
    except TypeError:
        return np.full(3, float(value))


def _multiply_operands(node):
    """(the texture's side, the factor of the other side or None when it is not
    constant, that side's socket) of a Multiply node, or None for any other node. A Mix
    multiplies A by (1 - f) + f B, a Multiply of B only at Factor 1."""
    if node.mute:
        return None
    if node.bl_idname == "ShaderNodeMath":
        if node.operation != "MULTIPLY":
            return None
        a, b = node.inputs[0], node.inputs[1]
        return (a, _constant(b), b) if a.is_linked else (b, _constant(a), a)
    if node.bl_idname not in MIX_IDNAMES or node.blend_type != "MULTIPLY":
        return None
    if node.bl_idname == "ShaderNodeMix":
        if node.data_type != "RGBA":
            return None
        sockets = {s.name: s for s in node.inputs if s.type in ("RGBA", "VALUE")
                   and (s.name == "Factor") == (s.type == "VALUE")}  # fmt: skip
        fac, a, b = sockets["Factor"], sockets["A"], sockets["B"]
    else:
        fac, a, b = node.inputs["Fac"], node.inputs["Color1"], node.inputs["Color2"]
    f = _constant(fac)
    if f is None:
        return a if a.is_linked else b, None, fac
    f = min(max(float(f[0]), 0.0), 1.0)
    if a.is_linked or not b.is_linked:
        other = _constant(b)
        return a, None if other is None else (1.0 - f) + f * other, b
    other = _constant(a)
    return b, None if other is None or f < 1.0 else other, a


def _through_multiplies(feeder, warnings: Warnings, context: dict):
    """(the feeder behind the Multiply nodes in front of it, their product (3,)), or
    (None, None) where a Multiply's other side is neither constant nor vertex colours."""
    factor = np.ones(3)
    while feeder is not None:
        node, _ = feeder
        operands = _multiply_operands(node)
        if operands is None:
            return feeder, factor
        side, value, other = operands
        here = where(**context, node_name=node.name)
        if value is None:
            source = linked_node(other)
            if source is None or source[0].bl_idname not in ATTRIBUTE_IDNAMES:
                return None, None
            warnings.add(f'{here}: "{source[0].name}" ({source[0].bl_label}, vertex colours) '
                         f"is not rendered; the image is multiplied by white")  # fmt: skip
            value = np.ones(3)
        if getattr(node, "use_clamp", False) or getattr(node, "clamp_result", False):
            if np.any(value > 1.0):
                warnings.add(f"{here}: Clamp is not rendered")
        factor = factor * value
        feeder = linked_node(side)
    return None, None


def texture_input(socket, warnings: Warnings, context: dict, textures: TextureTable,
                  factors: bool = True):  # fmt: skip
    """The kernel texture input feeding ``socket`` (with its "uv_map"), or None when
    no Image Texture (through Separate Color and, with ``factors``, Multiply nodes)
    feeds it."""
    feeder = linked_node(socket)
    factor = np.ones(3)
    if factors:
        feeder, factor = _through_multiplies(feeder, warnings, context)
    if feeder is None:
        return None
    node, out = feeder
    channel = "a" if out.name == "Alpha" else "rgb"
    if node.bl_idname in SEPARATE_IDNAMES and not node.mute:
        if getattr(node, "mode", "RGB") != "RGB":
            return None
        channel = CHANNEL_OF_OUTPUT.get(out.name)
        inner = linked_node(node.inputs[0])
        if channel is None or inner is None:
            return None
        node, out = inner
        if out.name == "Alpha":
            return None
    if node.bl_idname != "ShaderNodeTexImage" or node.mute:
        return None
    here = where(**context, node_name=node.name)
    if node.image is None:
        warnings.add(f"{here}: the Image Texture has no image; renders magenta, as Cycles")
    interpolation = INTERPOLATIONS.get(node.interpolation)
    if interpolation is None:
        warnings.add(f"{here}: {node.interpolation} interpolation is rendered as Linear")
        interpolation = "linear"
    extension = EXTENSIONS.get(node.extension)
    if extension is None:
        warnings.add(f"{here}: the {node.extension.title()} extension is rendered as Repeat")
        extension = "repeat"
    if node.projection != "FLAT":
        warnings.add(f"{here}: {node.projection.title()} projection is rendered as Flat")
    mapping, uv_map = _vector_source(node, warnings, here)
    if node.image is None:
        index = textures.missing(here)
    else:
        index = textures.index(node.image, here)
    out = {
        "texture": index,
        "channel": channel,
        "interpolation": interpolation,
        "extension": extension,
        "mapping": mapping,
        "uv_map": uv_map,
    }
    if np.any(factor != 1.0):
        if socket.type == "RGBA":
            out["factor"] = [max(float(c), 0.0) for c in factor]
        else:
            if np.ptp(factor) > 0.0:
                warnings.add(f"{here}: a coloured factor on a scalar input renders with its "
                             f"luminance")  # fmt: skip
            out["factor"] = float(factor @ [0.2126, 0.7152, 0.0722])
    return out
