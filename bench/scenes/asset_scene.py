"""A small textured asset made in code and carried through glTF and USD as a user would.

The source file (``build_source``) has three meshes with UV maps and Principled BSDFs fed by
images generated here and saved as PNG files:

- "Tiles", a 4 m floor: a base colour (sRGB) of two tile colours and grout, an
  occlusion-roughness-metallic map (Non-Color, R G B, read through Separate Color; the
  occlusion reaches glTF through the "glTF Material Output" group), and a normal map of
  grooves along the grout;
- "Brass", a sphere: metallic from the same kind of packed map, 1 with a dielectric band
  at 0 (a textured Metallic), roughness rising from 0.25 to 0.45 around it;
- "Paint", a box: a striped base colour times a constant colour factor (a Mix node set to
  Multiply, which glTF writes as baseColorFactor), roughness 0.5 times 0.9 from the packed
  map (a Math node set to Multiply, glTF's roughnessFactor) and a normal map of bumps.

``export_asset`` writes it with Blender's glTF exporter (.glb, images embedded) and USD
exporter (.usda, images copied beside it); ``import_asset`` reads one into a fresh file
(``bpy.ops.import_scene.gltf``, ``bpy.ops.wm.usd_import``), which has no camera; ``stage``
adds what an artist adds: an HDRI world (an Environment Texture of an image made here, a
sky with a bright sun-like patch), an area light and a camera.
"""

from __future__ import annotations

import math
import os

import bpy
import numpy as np

from . import bpy_scene

TEXTURE_SIZE = 64
HDRI_SIZE = (128, 64)  # w, h
MATERIALS = ("Tiles", "Brass", "Paint")
FORMATS = ("gltf", "usd")


def _grid(n: int):
    c = (np.arange(n) + 0.5) / n
    return np.meshgrid(c, c)  # U along x (columns), V along y (rows, row 0 at the bottom)


def _image(folder: str, name: str, rgba: np.ndarray, colorspace: str):
    """An image datablock saved as folder/name.png (8 bits, as most assets ship)."""
    h, w = rgba.shape[:2]
    image = bpy.data.images.new(name, w, h, alpha=True)
    image.colorspace_settings.name = colorspace
    image.pixels.foreach_set(np.clip(rgba, 0.0, 1.0).astype(np.float32).reshape(-1))
    image.filepath_raw = os.path.join(folder, f"{name}.png")
    image.file_format = "PNG"
    image.save()
    return image


def _normal_map(height: np.ndarray, depth: float) -> np.ndarray:
    """Tangent-space normals (+x along u, +y along v, OpenGL as glTF) of a height field
    sampled on the unit square, encoded as (n + 1) / 2."""
    n = height.shape[0]
    dh_dv, dh_du = np.gradient(height * depth, 1.0 / n)
    normal = np.stack([-dh_du, -dh_dv, np.ones_like(height)], axis=-1)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    out = np.ones(height.shape + (4,))
    out[..., :3] = 0.5 * (normal + 1.0)
    return out


def _srgb(linear) -> np.ndarray:
    c = np.asarray(linear, np.float64)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def source_images(folder: str) -> dict:
    """The asset's images, made here and saved as PNG files in ``folder``."""
    n = TEXTURE_SIZE
    u, v = _grid(n)
    tiles = 4
    fu, fv = (u * tiles) % 1.0, (v * tiles) % 1.0
    grout = (np.minimum(fu, 1 - fu) < 0.06) | (np.minimum(fv, 1 - fv) < 0.06)
    checker = ((np.floor(u * tiles) + np.floor(v * tiles)) % 2).astype(bool)
    rgba = np.ones((n, n, 4))
    rgba[..., :3] = np.where(checker[..., None], [0.55, 0.22, 0.12], [0.75, 0.68, 0.55])
    rgba[grout, :3] = [0.12, 0.12, 0.12]
    rgba[..., :3] = _srgb(rgba[..., :3])
    images = {"tiles_color": _image(folder, "tiles_color", rgba, "sRGB")}
    orm = np.ones((n, n, 4))
    orm[..., 0] = np.where(grout, 0.6, 1.0)  # occlusion (glTF only; Cycles ignores it)
    orm[..., 1] = np.where(grout, 0.85, 0.35 + 0.1 * checker)
    orm[..., 2] = 0.0
    images["tiles_orm"] = _image(folder, "tiles_orm", orm, "Non-Color")
    groove = np.clip(1.0 - np.minimum(np.minimum(fu, 1 - fu), np.minimum(fv, 1 - fv)) / 0.08,
                     0.0, 1.0)  # fmt: skip
    images["tiles_normal"] = _image(folder, "tiles_normal", _normal_map(-groove, 0.02),
                                    "Non-Color")  # fmt: skip

    rgba = np.ones((n, n, 4))
    rgba[..., :3] = _srgb(np.array([0.9, 0.62, 0.3]) * (0.85 + 0.15 * u[..., None]))
    images["brass_color"] = _image(folder, "brass_color", rgba, "sRGB")
    orm = np.ones((n, n, 4))
    orm[..., 1] = 0.25 + 0.2 * u
    orm[..., 2] = np.where(np.abs(v - 0.5) < 0.08, 0.0, 1.0)  # a dielectric band
    images["brass_orm"] = _image(folder, "brass_orm", orm, "Non-Color")

    rgba = np.ones((n, n, 4))
    stripe = (np.floor(u * 6) % 2).astype(bool)
    rgba[..., :3] = _srgb(np.where(stripe[..., None], [0.1, 0.25, 0.6], [0.8, 0.8, 0.75]))
    images["paint_color"] = _image(folder, "paint_color", rgba, "sRGB")
    orm = np.ones((n, n, 4))
    orm[..., 1] = 0.5
    orm[..., 2] = 0.0
    images["paint_orm"] = _image(folder, "paint_orm", orm, "Non-Color")
    bumps = 0.5 + 0.5 * np.sin(2 * math.pi * 4 * u) * np.sin(2 * math.pi * 4 * v)
    images["paint_normal"] = _image(folder, "paint_normal", _normal_map(bumps, 0.01), "Non-Color")
    return images


def _gltf_output_group():
    """The glTF exporter's "glTF Material Output" group (an Occlusion input), as its add-on
    makes it: the one place glTF's occlusion texture lives in a Blender material."""
    group = bpy.data.node_groups.get("glTF Material Output")
    if group is None:
        group = bpy.data.node_groups.new("glTF Material Output", "ShaderNodeTree")
        group.interface.new_socket("Occlusion", in_out="INPUT", socket_type="NodeSocketFloat")
    return group


def _principled_material(name: str, color, orm, normal=None, tint=None, roughness_factor=None,
                         occlusion=False):  # fmt: skip
    mat = bpy.data.materials.new(name)
    bpy_scene._use_nodes(mat)
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    bsdf = nodes.get("Principled BSDF")
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = color
    base = tex.outputs["Color"]
    if tint is not None:
        mix = nodes.new("ShaderNodeMix")
        mix.data_type, mix.blend_type = "RGBA", "MULTIPLY"
        mix.inputs["Factor"].default_value = 1.0
        mix.inputs["B"].default_value = (*tint, 1.0)
        links.new(base, mix.inputs["A"])
        base = mix.outputs["Result"]
    links.new(base, bsdf.inputs["Base Color"])
    packed = nodes.new("ShaderNodeTexImage")
    packed.image = orm
    separate = nodes.new("ShaderNodeSeparateColor")
    links.new(packed.outputs["Color"], separate.inputs["Color"])
    rough = separate.outputs["Green"]
    if roughness_factor is not None:
        multiply = nodes.new("ShaderNodeMath")
        multiply.operation = "MULTIPLY"
        multiply.inputs[1].default_value = roughness_factor
        links.new(rough, multiply.inputs[0])
        rough = multiply.outputs["Value"]
    links.new(rough, bsdf.inputs["Roughness"])
    links.new(separate.outputs["Blue"], bsdf.inputs["Metallic"])
    if occlusion:
        group = nodes.new("ShaderNodeGroup")
        group.node_tree = _gltf_output_group()
        links.new(separate.outputs["Red"], group.inputs["Occlusion"])
    if normal is not None:
        ntex = nodes.new("ShaderNodeTexImage")
        ntex.image = normal
        normal_map = nodes.new("ShaderNodeNormalMap")
        links.new(ntex.outputs["Color"], normal_map.inputs["Color"])
        links.new(normal_map.outputs["Normal"], bsdf.inputs["Normal"])
    return mat


def build_source(folder: str) -> None:
    """The asset in a fresh file (meshes and materials only, no camera, light or world)."""
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    images = source_images(folder)
    tiles = _principled_material("Tiles", images["tiles_color"], images["tiles_orm"],
                                 images["tiles_normal"], occlusion=True)  # fmt: skip
    brass = _principled_material("Brass", images["brass_color"], images["brass_orm"])
    paint = _principled_material("Paint", images["paint_color"], images["paint_orm"],
                                 images["paint_normal"], tint=(0.9, 0.85, 0.8),
                                 roughness_factor=0.9)  # fmt: skip
    bpy_scene.add_plane("Floor", tiles, 4.0)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.55, location=(-0.7, 0.2, 0.55), segments=48,
                                         ring_count=24)  # fmt: skip
    ball = bpy.context.active_object
    ball.name = "Ball"
    bpy.ops.object.shade_smooth()
    ball.data.materials.append(brass)
    bpy.ops.mesh.primitive_cube_add(size=0.8, location=(0.65, 0.3, 0.4),
                                    rotation=(0.0, 0.0, math.radians(30)))  # fmt: skip
    box = bpy.context.active_object
    box.name = "Box"
    box.data.materials.append(paint)


def export_asset(folder: str) -> dict:
    """Build the source and write it as folder/asset.glb and folder/asset.usda: {format: path}."""
    build_source(folder)
    paths = {"gltf": os.path.join(folder, "asset.glb"), "usd": os.path.join(folder, "asset.usda")}
    bpy.ops.export_scene.gltf(filepath=paths["gltf"], export_format="GLB")
    bpy.ops.wm.usd_export(filepath=paths["usd"])
    return paths


def import_asset(path: str) -> bpy.types.Scene:
    """A fresh file with the asset imported from a .glb or .usda file, as a user would."""
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    if path.endswith((".glb", ".gltf")):
        bpy.ops.import_scene.gltf(filepath=path)
    else:
        bpy.ops.wm.usd_import(filepath=path)
    return bpy.context.scene


def hdri_pixels() -> np.ndarray:
    """(h, w, 4) float32 scene-linear sky: a blue-to-white gradient above the horizon, a
    dark brown ground below it, and a bright sun-like patch 40 degrees up."""
    w, h = HDRI_SIZE
    u, v = np.meshgrid((np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h)
    elevation = (v - 0.5) * math.pi  # row 0 at the bottom: v = 0 the nadir
    sky = np.clip(np.sin(elevation), 0.0, 1.0)[..., None]
    px = np.ones((h, w, 4), np.float32)
    px[..., :3] = np.where(elevation[..., None] > 0, (1 - sky) * [0.9, 0.9, 0.85] + sky * [0.25, 0.4, 0.8],
                           [0.12, 0.1, 0.08])  # fmt: skip
    phi = (0.5 - u) * 2 * math.pi  # Blender's equirectangular azimuth
    sun = (np.abs(elevation - math.radians(40)) < math.radians(4)) & (
        np.abs(np.angle(np.exp(1j * (phi - math.radians(-60))))) < math.radians(5)
    )
    px[sun, :3] = [60.0, 55.0, 45.0]
    return px


def stage(scene, width: int, height: int, hdri_strength: float = 1.0) -> None:
    """What an artist adds to the imported asset: an HDRI world, an area light, a camera,
    and a film of width x height."""
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.use_compositing = scene.render.use_sequencer = False
    world = bpy.data.worlds.new("HDRI")
    scene.world = world
    bpy_scene.set_world((0.0, 0.0, 0.0), hdri_strength)
    w, h = HDRI_SIZE
    image = bpy.data.images.new("sky.exr", w, h, alpha=True, float_buffer=True)
    image.colorspace_settings.name = "Linear Rec.709"
    image.pixels.foreach_set(hdri_pixels().reshape(-1))
    image.pack()
    nodes, links = world.node_tree.nodes, world.node_tree.links
    env = nodes.new("ShaderNodeTexEnvironment")
    env.image = image
    links.new(env.outputs["Color"], nodes["Background"].inputs["Color"])
    bpy_scene.add_area_light("Key", (-2.0, -2.5, 3.0), (0.0, 0.0, 0.4), 150.0, 1.0)
    bpy_scene.add_camera((0.4, -3.4, 1.7), (0.0, 0.2, 0.35), lens=40.0)
