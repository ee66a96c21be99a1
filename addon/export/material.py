"""Materials: the node feeding the Material Output's Surface, as a kernel material.

Mapping (README, "Materials"):
- Fast Lerp node: ``lerp`` with its Color and Smoothness.
- Diffuse BSDF: ``diffuse`` (the paper's s = 0); a Roughness above 0 (Oren-Nayar)
  is rendered Lambertian, with a warning.
- Glossy BSDF: ``ggx`` with its Color and Roughness (Blender's GGX, no Fresnel);
  Multiscatter GGX is ``ggx`` with Cycles' energy compensation (``multiscatter``);
  Beckmann, Ashikhmin-Shirley and anisotropy are rendered as isotropic GGX, with a
  warning.
- Measured BRDF node (addon/measured.py): ``measured`` with its MERL file (measured.py);
  without a readable file its fitted Fast Lerp proxy, with a warning.
- Emission: ``emission`` with its Color and Strength.
- Principled BSDF: its layers as Cycles 4.x builds them: Metallic 0 is
  ``dielectric`` (the specular layer of IOR, Specular IOR Level, Specular Tint and
  Roughness over the diffuse Base Color, weighted as closure_layering_weight),
  Metallic 1 is ``metal`` (F82-Tint Fresnel of Base Color and Specular Tint),
  Metallic between 0 and 1, or from a texture, a ``mix`` of the two (Cycles' split by
  Metallic, sampled as a Mix Shader). The distribution (Multiscatter GGX or GGX)
  carries over. Emission Color x Strength is added as the material's emission.
  Transmission, Coat, Sheen, Subsurface, Diffuse Roughness, Anisotropy, Thin Film
  and Alpha below 1 are not rendered, with a warning.
- The scene's Glossy Sampler (``scene.fast_lerp.glossy_sampler``): GGX renders the
  above exactly; Fast Lerp renders the Glossy BSDF as ``lerp`` and Principled's
  specular lobes as the Fast Lerp lobe, at the smoothness whose calibrated roughness
  (calibration.proxy_roughness) is the input's (``smoothness_for_roughness``), the
  trade of speed for accuracy for scenes made without the Fast Lerp node; a textured
  Roughness keeps GGX, with a warning.
- Mix Shader and Add Shader of any of these, nested: ``mix`` (Fac constant or
  an image texture) and ``add``; an unlinked shader socket is black.
- No surface shader linked: black, as Cycles.
- Anything else: a warning naming object, material and node, and the fallback
  ``diffuse`` of the node's Color (or Base Color) input, else grey 0.8.
Image textures (texture.py) are read on Fast Lerp Color and Smoothness,
Diffuse and Glossy Color and Roughness, Principled Base Color, Roughness and
Metallic, and the Emission Color of a Principled BSDF or Emission node that is not
inside a Mix or Add Shader (``emission_color``); a tangent-space Normal Map node of an Image Texture on their Normal
input (Strength constant). Bump and other normal sources are warned about. Inputs linked to other nodes render with the input's own value, with
a warning; RGB and Value nodes are read as constants.
"""

import copy

from .. import calibration
from .diagnostics import Warnings, where
from .measured import MEASURED_IDNAME, describe_measured
from .sockets import linked_node, rgb, socket_value, uses_nodes
from .texture import texture_input

NODE_IDNAME = "ShaderNodeFastLerp"
GLOSSY_IDNAMES = {"ShaderNodeBsdfAnisotropic", "ShaderNodeBsdfGlossy"}
DEFAULT_SURFACE = {"type": "diffuse", "color": [0.8, 0.8, 0.8], "name": "default surface"}
FALLBACK_GREY = [0.8, 0.8, 0.8]

# Principled BSDF inputs that change the look, with the value at which they are off.
PRINCIPLED_IGNORED = (
    ("Transmission Weight", 0.0),
    ("Coat Weight", 0.0),
    ("Sheen Weight", 0.0),
    ("Subsurface Weight", 0.0),
    ("Diffuse Roughness", 0.0),
    ("Anisotropic", 0.0),
    ("Thin Film Thickness", 0.0),
)
GLOSSY_SAMPLERS = ("GGX", "FAST_LERP")  # properties.py GLOSSY_SAMPLER_ITEMS


def _smoothness_grid(n: int = 1001):
    """(roughness, s) of calibration.proxy_roughness on an s grid, for the inverse."""
    grid = [i / (n - 1) for i in range(n)]
    return [calibration.proxy_roughness(s) for s in grid], grid


def smoothness_for_roughness(roughness: float) -> float:
    """The Fast Lerp smoothness whose calibrated proxy roughness is ``roughness``: the
    largest s whose proxy_roughness is at least it (the proxy's roughness falls with s
    above the first knots), so a mirror maps to s = 1 and roughness 1 to s = 0."""
    rough, grid = _smoothness_grid()
    r = min(max(float(roughness), 0.0), 1.0)
    best = 0.0
    for s, pr in zip(grid, rough, strict=True):
        if pr >= r:
            best = s
    return best


def active_output(node_tree, idname: str = "ShaderNodeOutputMaterial"):
    """The output node Cycles renders: the active one targeting All or Cycles."""
    outputs = [n for n in node_tree.nodes if n.bl_idname == idname and not n.mute]
    for node in outputs:
        if node.is_active_output and getattr(node, "target", "ALL") in ("ALL", "CYCLES"):
            return node
    for node in outputs:
        if getattr(node, "target", "ALL") in ("ALL", "CYCLES"):
            return node
    return None


def describe_material(
    material, obj_name: str, warnings: Warnings, textures=None, glossy_sampler: str = "GGX"
) -> dict:
    """The kernel material for a Blender material (None: Cycles' default surface);
    ``textures`` (texture.TextureTable) loads the images it uses, or None to read
    every input as a constant. Texture inputs carry the "uv_map" they read.
    ``glossy_sampler`` is the scene's Glossy Sampler (GLOSSY_SAMPLERS)."""
    if material is None:
        return dict(DEFAULT_SURFACE)
    context = {"obj_name": obj_name, "material_name": material.name}
    name = material.name
    if not uses_nodes(material):
        return {"type": "diffuse", "color": rgb(material.diffuse_color), "name": name}
    output = active_output(material.node_tree)
    if output is None:
        warnings.add(f"{where(**context)}: no Material Output node; renders black")
        return {"type": "diffuse", "color": [0.0, 0.0, 0.0], "name": name}
    for unused in ("Volume", "Displacement"):
        if unused in output.inputs and output.inputs[unused].is_linked:
            warnings.add(f"{where(**context, node_name=output.name)}: {unused} is not rendered")
    feeder = linked_node(output.inputs["Surface"])
    if feeder is None:
        return {"type": "diffuse", "color": [0.0, 0.0, 0.0], "name": name}
    node = feeder[0]
    context.update(textures=textures, glossy_sampler=glossy_sampler)
    out = describe_shader_node(node, warnings, context)
    out["name"] = name
    return out


def describe_shader_node(node, warnings: Warnings, context: dict) -> dict:
    """The kernel material of one shader node, or the fallback with a warning."""
    idname = node.bl_idname
    textures = context.get("textures")
    lerp = context.get("glossy_sampler", "GGX") == "FAST_LERP"
    nested = context.get("nested", False)  # inside a Mix or Add Shader
    inner = context
    context = {
        k: v for k, v in context.items() if k not in ("textures", "glossy_sampler", "nested")
    }
    here = where(**context, node_name=node.name)

    def value(input_name):
        return socket_value(node, input_name, warnings, context)

    def textured(input_name, convert):
        """The input's texture input, or its constant through ``convert``."""
        if textures is not None:
            tex = texture_input(node.inputs[input_name], warnings, context, textures)
            if tex is not None:
                return tex
        return convert(value(input_name))

    if node.mute:
        warnings.add(f"{here}: the shader node is muted; renders black")
        return {"type": "diffuse", "color": [0.0, 0.0, 0.0]}
    if idname == NODE_IDNAME:
        s = textured("Smoothness", _unit)
        out = {"type": "lerp", "color": textured("Color", rgb), "smoothness": s}
        return _with_normal_map(out, node, warnings, context, textures)
    if idname == MEASURED_IDNAME:
        out = describe_measured(node, here, warnings)
        return _with_normal_map(out, node, warnings, context, textures)
    if idname == "ShaderNodeBsdfDiffuse":
        if node.inputs["Roughness"].is_linked or value("Roughness") > 0.0:
            warnings.add(f"{here}: Diffuse Roughness (Oren-Nayar) is rendered as Lambertian")
        out = {"type": "diffuse", "color": textured("Color", rgb)}
        return _with_normal_map(out, node, warnings, context, textures)
    if idname in GLOSSY_IDNAMES:
        out = _glossy(node, value, textured, here, warnings, lerp)
        return _with_normal_map(out, node, warnings, context, textures)
    if idname == "ShaderNodeEmission":
        color = rgb(value("Color")) if nested else textured("Color", rgb)
        out = {"type": "emission", "color": color, "strength": max(value("Strength"), 0.0)}
        if isinstance(color, dict):  # the image's colour times the strength
            out.update(color=color.pop("factor", [1.0, 1.0, 1.0]), emission_color=color)
        return out
    if idname in ("ShaderNodeMixShader", "ShaderNodeAddShader"):
        return _mix(node, textured, here, warnings, dict(inner, nested=True))
    if idname == "ShaderNodeBsdfPrincipled":
        out = _principled(node, value, textured, here, warnings, lerp, nested)
        return _with_normal_map(out, node, warnings, context, textures)
    return _fallback(node, value, here, warnings)


BLACK = {"type": "diffuse", "color": [0.0, 0.0, 0.0]}


def _mix(node, textured, here: str, warnings: Warnings, context: dict) -> dict:
    """A Mix Shader ((1 - Fac) A + Fac B) or Add Shader (A + B) of the shaders linked
    to it, nested as the node tree is; an unlinked shader socket is black, as Cycles."""
    children = []
    for socket in [s for s in node.inputs if s.type == "SHADER"][:2]:
        feeder = linked_node(socket)
        children.append(
            dict(BLACK) if feeder is None else describe_shader_node(feeder[0], warnings, context)
        )
    a, b = children
    if node.bl_idname == "ShaderNodeAddShader":
        return {"type": "add", "a": a, "b": b}
    factor = textured("Fac", _unit)
    if isinstance(factor, dict) and (_emits(a) or _emits(b)):
        warnings.add(f"{here}: a textured Fac over an emitting shader renders with Fac's value")
        factor = _unit(float(node.inputs["Fac"].default_value))
    return {"type": "mix", "factor": factor, "a": a, "b": b}


def _emits(description: dict) -> bool:
    if description["type"] in ("mix", "add"):
        return _emits(description["a"]) or _emits(description["b"])
    if description["type"] == "emission":
        return description["strength"] > 0
    return max(description.get("emission", [0.0])) > 0


def _with_normal_map(out: dict, node, warnings: Warnings, context: dict, textures) -> dict:
    """``out`` with the tangent-space Normal Map node feeding the shader's Normal input
    (an Image Texture on its Color); anything else on Normal is warned about."""
    here = where(**context, node_name=node.name)
    feeder = linked_node(node.inputs["Normal"]) if "Normal" in node.inputs else None
    if feeder is None:
        return out
    src = feeder[0]
    src_here = where(**context, node_name=src.name)
    if src.bl_idname != "ShaderNodeNormalMap" or src.mute:
        warnings.add(
            f'{here}: the Normal input from "{src.name}" ({src.bl_label}) is not rendered '
            f"(shading normal used); Normal Map nodes are"
        )
        return out
    if src.space != "TANGENT":
        warnings.add(f"{src_here}: {src.space.title()} space normal maps are not rendered")
        return out
    if src.inputs["Strength"].is_linked:
        warnings.add(f"{src_here}: a linked Strength is rendered with its own value")
    tex = None
    if textures is not None:
        tex = texture_input(src.inputs["Color"], warnings, context, textures, factors=False)
    if tex is None:
        if src.inputs["Color"].is_linked:
            warnings.add(
                f"{src_here}: Color is not an Image Texture; the normal map is not rendered"
            )
        return out
    if src.uv_map and tex["uv_map"] not in (None, src.uv_map):
        warnings.add(
            f"{src_here}: the tangents' UV map differs from the image's; the image's is used"
        )
    tex["strength"] = max(float(src.inputs["Strength"].default_value), 0.0)
    _set_normal_map(out, tex)
    return out


def _set_normal_map(out: dict, tex: dict) -> None:
    """The normal map on every leaf of ``out`` (a Principled's mix of layers: each)."""
    if out["type"] in ("mix", "add"):
        _set_normal_map(out["a"], tex)
        _set_normal_map(out["b"], dict(tex))
    else:
        out["normal_map"] = tex


def _unit(x) -> float:
    return min(max(x, 0.0), 1.0)


def _lerp_smoothness(roughness, here: str, warnings: Warnings):
    """The Fast Lerp s standing for a constant roughness; None (GGX) for a texture."""
    if isinstance(roughness, dict):
        warnings.add(f"{here}: a textured Roughness is rendered with GGX under the Fast Lerp "
                     f"glossy sampler")  # fmt: skip
        return None
    return smoothness_for_roughness(roughness)


def _glossy(node, value, textured, here: str, warnings: Warnings, lerp: bool) -> dict:
    roughness = textured("Roughness", _unit)
    distribution = getattr(node, "distribution", "GGX")
    if distribution not in ("GGX", "MULTI_GGX"):
        warnings.add(f"{here}: the {distribution} distribution is rendered as GGX")
    if "Anisotropy" in node.inputs and value("Anisotropy") != 0.0:
        warnings.add(f"{here}: Anisotropy is not rendered (isotropic GGX)")
    color = textured("Color", rgb)
    s = _lerp_smoothness(roughness, here, warnings) if lerp else None
    if s is not None:
        return {"type": "lerp", "color": color, "smoothness": s}
    return {
        "type": "ggx",
        "color": color,
        "roughness": roughness,
        "multiscatter": distribution == "MULTI_GGX",
    }


def _principled(
    node, value, textured, here: str, warnings: Warnings, lerp: bool, nested: bool
) -> dict:
    metallic = textured("Metallic", _unit)
    color = textured("Base Color", rgb)
    roughness = textured("Roughness", _unit)
    for input_name, off in PRINCIPLED_IGNORED:
        if input_name in node.inputs and value(input_name) != off:
            warnings.add(f"{here}: {input_name} is not rendered")
    emission, emission_color = [0.0, 0.0, 0.0], None
    if "Emission Strength" in node.inputs and value("Emission Strength") > 0.0:
        strength = value("Emission Strength")
        glow = rgb(value("Emission Color")) if nested else textured("Emission Color", rgb)
        if isinstance(glow, dict):  # the image's colour times the strength (and factor)
            factor = glow.pop("factor", [1.0, 1.0, 1.0])
            emission, emission_color = [strength * f for f in factor], glow
        else:
            emission = [c * strength for c in glow]
    if "Alpha" in node.inputs and value("Alpha") < 1.0:
        warnings.add(f"{here}: Alpha below 1 is not rendered (opaque)")
    distribution = getattr(node, "distribution", "MULTI_GGX")
    layer = {
        "color": color,
        "roughness": roughness,
        "specular_tint": rgb(value("Specular Tint")),
        "multiscatter": distribution == "MULTI_GGX",
    }
    if lerp:
        s = _lerp_smoothness(roughness, here, warnings)
        if s is not None:
            layer["smoothness"] = s
    metal = dict(layer, type="metal")
    dielectric = dict(
        copy.deepcopy(layer),  # its own texture inputs: the export pops their UV maps
        type="dielectric",
        ior=max(float(value("IOR")), 1e-5),
        specular_ior_level=max(float(value("Specular IOR Level")), 0.0),
    )
    if metallic == 1.0:
        out = metal
    elif metallic == 0.0:
        out = dielectric
    else:
        out = {"type": "mix", "factor": metallic, "a": dielectric, "b": metal}
    if max(emission) > 0.0:
        out["emission"] = emission
        if emission_color is not None:
            out["emission_color"] = emission_color
    return out


def _fallback(node, value, here: str, warnings: Warnings) -> dict:
    color = FALLBACK_GREY
    for input_name in ("Color", "Base Color"):
        socket = node.inputs.get(input_name)
        if socket is not None and getattr(socket, "type", "") == "RGBA":
            color = rgb(value(input_name))
            break
    warnings.add(
        f'{here}: "{node.bl_label}" ({node.bl_idname}) is not supported by Fast Lerp; '
        f"rendered as a diffuse surface of colour {tuple(round(c, 3) for c in color)}"
    )
    return {"type": "diffuse", "color": color}
