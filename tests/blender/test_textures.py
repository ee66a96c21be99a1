"""Image textures through the add-on: FAST_LERP against Cycles on textured planes made in
the test (generated checker and gradient images, sRGB and Non-Color, packed and next to
the .blend, Mapping and Separate Color), per-pixel statistics as test_physics.py; the
exporter loads each image once, only when a rendered material reads it, and names a
missing image, a missing UV map and NaN texels."""

import math
import os

import bpy
import numpy as np
import pytest
from stats import assert_same_image

BOUNCES = 2
CYCLES_SAMPLES = 64
FAST_LERP_SAMPLES = 512
SIDE = 24


def _image(name, kind, colorspace, size=8, is_float=False):
    """A generated checker (two colours) or gradient image, set pixel by pixel."""
    image = bpy.data.images.new(name, size, size, alpha=True, float_buffer=is_float)
    image.colorspace_settings.name = colorspace  # before the pixels: it regenerates them
    i, j = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    px = np.ones((size, size, 4), np.float32)
    if kind == "checker":
        odd = (i + j) % 2 == 1
        px[..., :3] = np.where(odd[..., None], [0.1, 0.35, 0.8], [0.9, 0.2, 0.1])
    else:
        px[..., 0] = (j + 0.5) / size
        px[..., 1] = 1.0 - (i + 0.5) / size
        px[..., 2] = 0.5
    image.pixels.foreach_set(px.reshape(-1))
    image.pack()  # a generated image is packed as a user's painted one
    return image


def _textured_material(name, shader, image, *, socket="Color", mapping=None, separate=None,
                       interpolation="Linear", extension="REPEAT", roughness=0.3):  # fmt: skip
    """A material of one shader whose ``socket`` reads ``image`` (through a Mapping node
    and a Separate Color output when given)."""
    mat = bpy.data.materials.new(name)
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    for node in list(nodes):
        if node.bl_idname != "ShaderNodeOutputMaterial":
            nodes.remove(node)
    output = nodes.get("Material Output") or nodes.new("ShaderNodeOutputMaterial")
    bsdf = nodes.new(shader)
    if "Roughness" in bsdf.inputs:
        bsdf.inputs["Roughness"].default_value = 0.0 if shader.endswith("Diffuse") else roughness
    if shader == "ShaderNodeBsdfGlossy":
        bsdf.distribution = "GGX"
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = image
    tex.interpolation = interpolation
    tex.extension = extension
    uv = nodes.new("ShaderNodeUVMap")
    uv.uv_map = "UVMap"
    vector = uv.outputs["UV"]
    if mapping is not None:
        m = nodes.new("ShaderNodeMapping")
        m.inputs["Location"].default_value = mapping[0]
        m.inputs["Rotation"].default_value = mapping[1]
        m.inputs["Scale"].default_value = mapping[2]
        links.new(vector, m.inputs["Vector"])
        vector = m.outputs["Vector"]
    links.new(vector, tex.inputs["Vector"])
    source = tex.outputs["Color"]
    if separate is not None:
        sep = nodes.new("ShaderNodeSeparateColor")
        links.new(source, sep.inputs["Color"])
        source = sep.outputs[separate]
    links.new(source, bsdf.inputs[socket])
    links.new(bsdf.outputs[0], output.inputs["Surface"])
    return mat


def _plane_scene(fresh, make_material):
    """The plane of material ``make_material()`` seen from above under a grey world
    and a tilted area light."""
    scene = fresh.empty_scene(SIDE, SIDE)
    mat = make_material()
    fresh.set_world(scene.world, (0.5, 0.5, 0.5), 1.0)
    fresh.add_mesh_object("Plane", "plane", mat, smooth=False, size=2.0)
    fresh.add_camera((0.3, -1.2, 2.2), (0.0, 0.0, 0.0), lens=40.0)
    fresh.add_light("AREA", (1.0, -1.0, 2.0), (math.radians(30), math.radians(20), 0),
                    energy=60.0, size=1.0)  # fmt: skip
    return scene


CASES = {
    "diffuse_checker_srgb": ("ShaderNodeBsdfDiffuse", "checker", "sRGB", {}),
    "diffuse_gradient_noncolor_mapped": (
        "ShaderNodeBsdfDiffuse", "gradient", "Non-Color",
        {"mapping": ((0.2, -0.1, 0), (0, 0, math.radians(30)), (2.0, 1.5, 1)),
         "extension": "EXTEND"},
    ),
    "glossy_checker_srgb_closest": (
        "ShaderNodeBsdfGlossy", "checker", "sRGB", {"interpolation": "Closest"},
    ),
    "glossy_roughness_from_green": (
        "ShaderNodeBsdfGlossy", "gradient", "Non-Color",
        {"socket": "Roughness", "separate": "Green"},
    ),
    "diffuse_checker_clip_scaled": (
        "ShaderNodeBsdfDiffuse", "checker", "sRGB",
        {"mapping": ((0, 0, 0), (0, 0, 0), (1.4, 1.4, 1)), "extension": "CLIP"},
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", list(CASES))
def test_textured_plane_matches_cycles(fresh, case):
    shader, kind, colorspace, options = CASES[case]

    def make_material():
        image = _image(f"{case}.png", kind, colorspace)
        return _textured_material(case, shader, image, **options)

    def build():
        return _plane_scene(fresh, make_material)

    scene = build()
    reference, var_ref, dof = fresh.cycles_reference(scene, CYCLES_SAMPLES, BOUNCES)
    scene = build()
    image, var_image = fresh.fast_lerp_render(scene, FAST_LERP_SAMPLES, BOUNCES, seed=3)
    warnings = fresh.session_module().LAST_RENDER.warnings
    assert not any("Image" in w or "texture" in w.lower() for w in warnings), warnings
    assert reference.std() > 0.02, "the texture must show in the reference"
    assert_same_image(image, var_image, reference, var_ref, dof, label=case)


def test_images_packed_and_next_to_the_blend_load_once_and_unused_ones_not(fresh, extension,
                                                                           tmp_path):  # fmt: skip
    export = extension.addon.export
    scene = fresh.empty_scene(8, 8)
    fresh.add_camera((0, -3, 2), (0, 0, 0))
    on_disk = _image("disk", "checker", "sRGB")
    on_disk.filepath_raw = str(tmp_path / "disk.png")
    on_disk.file_format = "PNG"
    on_disk.save()
    bpy.data.images.remove(on_disk)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "scene.blend"))
    disk = bpy.data.images.load("//disk.png")  # relative to the .blend
    packed = _image("packed", "gradient", "Non-Color")
    packed.pack()
    unused = _image("unused", "checker", "sRGB", size=64)
    a = _textured_material("A", "ShaderNodeBsdfDiffuse", disk)
    b = _textured_material("B", "ShaderNodeBsdfGlossy", disk, roughness=0.5)
    c = _textured_material("C", "ShaderNodeBsdfDiffuse", packed)
    _textured_material("Unused", "ShaderNodeBsdfDiffuse", unused)
    for i, mat in enumerate((a, b, c)):
        fresh.add_mesh_object(f"P{i}", "plane", mat, smooth=False, location=(2 * i, 0, 0))
    out = export.export_scene(bpy.context.evaluated_depsgraph_get())
    names = sorted(t.name for t in out.scene.textures)
    assert names == ["disk.png", "packed"], names
    assert out.texture_bytes == 2 * 8 * 8 * 4
    disk_texture = next(t for t in out.scene.textures if t.name == "disk.png")
    assert disk_texture.colorspace == "srgb" and disk_texture.pixels.shape == (8, 8, 4)
    assert not out.warnings, out.warnings
    assert all(m.uvs is not None for m in out.scene.meshes)
    del scene


def test_bad_texture_input_is_named_and_renders(fresh, extension, tmp_path):
    export = extension.addon.export
    scene = fresh.empty_scene(8, 8)
    fresh.set_world(scene.world, (1.0, 1.0, 1.0), 1.0)
    fresh.add_camera((0, 0, 3), (0, 0, 0))
    missing = bpy.data.images.new("nowhere.png", 4, 4)
    missing.source = "FILE"
    missing.filepath = str(tmp_path / "nowhere.png")
    nan = _image("nan.exr", "gradient", "Linear Rec.709", is_float=True)
    px = np.ones(8 * 8 * 4, np.float32)
    px[::7] = np.nan
    nan.pixels.foreach_set(px)
    a = _textured_material("Missing", "ShaderNodeBsdfDiffuse", missing)
    b = _textured_material("NaN", "ShaderNodeBsdfDiffuse", nan)
    p = fresh.add_mesh_object("Missing", "plane", a, smooth=False, size=2.0)
    q = fresh.add_mesh_object("NoUV", "plane", b, smooth=False, location=(5, 0, 0))
    q.data.uv_layers.remove(q.data.uv_layers[0])
    out = export.export_scene(bpy.context.evaluated_depsgraph_get())
    text = "\n".join(out.warnings)
    assert "nowhere.png" in text and "magenta" in text, text
    assert "non-finite" in text and "nan.exr" in text, text
    assert 'object "NoUV"' in text and "UV map 'UVMap' is missing" in text, text
    image, _ = fresh.fast_lerp_render(scene, 16, 1)
    centre = image[3:5, 3:5].mean(axis=(0, 1))
    assert centre[0] > 0.8 and centre[1] < 0.05 and centre[2] > 0.8, centre  # magenta
    del p


def test_principled_base_color_and_metal_roughness_read_their_textures(fresh, extension):
    export = extension.addon.export
    fresh.empty_scene(8, 8)
    fresh.add_camera((0, -3, 2), (0, 0, 0))
    image = _image("orm", "gradient", "Non-Color")
    mat = _textured_material("Metal", "ShaderNodeBsdfPrincipled", image, socket="Roughness",
                             separate="Green")  # fmt: skip
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Metallic"].default_value = 1.0
    mat.node_tree.links.new(
        mat.node_tree.nodes["Image Texture"].outputs["Color"], bsdf.inputs["Base Color"]
    )
    fresh.add_mesh_object("Plane", "plane", mat, smooth=False)
    out = export.export_scene(bpy.context.evaluated_depsgraph_get())
    m = out.scene.materials[0]
    assert m["type"] == "metal"
    assert m["roughness"]["channel"] == "g" and m["color"]["channel"] == "rgb"
    assert m["roughness"]["texture"] == m["color"]["texture"] == 0
    assert len(out.scene.textures) == 1


def _normal_map_image(size=16):
    """Non-Color waves along u: n = normalize(-0.6 sin(4 pi u), 0.3, 1) in tangent space."""
    image = bpy.data.images.new("waves", size, size, alpha=True)
    image.colorspace_settings.name = "Non-Color"
    u = (np.arange(size) + 0.5) / size
    n = np.stack(
        [
            -0.6 * np.sin(4 * np.pi * u),
            np.full(size, float(os.environ.get("NMY", "0.3"))),
            np.ones(size),
        ],
        -1,
    )
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    px = np.ones((size, size, 4), np.float32)
    px[..., :3] = 0.5 + 0.5 * n[None, :, :]
    image.pixels.foreach_set(px.reshape(-1))
    image.pack()
    return image


@pytest.mark.parametrize("shader", ["ShaderNodeBsdfDiffuse", "ShaderNodeBsdfGlossy"])
def test_normal_mapped_plane_matches_cycles(fresh, shader):
    def make_material():
        mat = _textured_material("Bumpy", shader, _normal_map_image(), roughness=0.4)
        nodes, links = mat.node_tree.nodes, mat.node_tree.links
        bsdf = next(n for n in nodes if n.bl_idname.startswith("ShaderNodeBsdf"))
        tex = nodes["Image Texture"]
        links.remove(next(link for link in mat.node_tree.links if link.from_node == tex))
        bsdf.inputs["Color"].default_value = (0.8, 0.7, 0.6, 1.0)
        normal_map = nodes.new("ShaderNodeNormalMap")
        normal_map.uv_map = "UVMap"
        normal_map.inputs["Strength"].default_value = 0.8
        links.new(tex.outputs["Color"], normal_map.inputs["Color"])
        links.new(normal_map.outputs["Normal"], bsdf.inputs["Normal"])
        return mat

    scene = _plane_scene(fresh, make_material)
    reference, var_ref, dof = fresh.cycles_reference(scene, CYCLES_SAMPLES, BOUNCES)
    scene = _plane_scene(fresh, make_material)
    image, var_image = fresh.fast_lerp_render(scene, FAST_LERP_SAMPLES, BOUNCES, seed=3)
    warnings = fresh.session_module().LAST_RENDER.warnings
    assert not any("Normal" in w for w in warnings), warnings
    assert_same_image(image, var_image, reference, var_ref, dof, label=f"normal map {shader}")
    # the waves show: the plane is not flat-shaded
    flat_scene = _plane_scene(
        fresh, lambda: _textured_material("Flat", shader, _normal_map_image())
    )
    assert (
        np.abs(reference - fresh.cycles_reference(flat_scene, 16, BOUNCES, seeds=2)[0]).mean()
        > 0.01
    )


def test_mix_shader_with_a_textured_factor_matches_cycles(fresh):
    # Fac from a Non-Color gradient's red channel (through Separate Color) mixes a red
    # Diffuse and a Glossy; an Add Shader nests a dim Diffuse on the Glossy side.
    def make_material():
        image = _image("fac", "gradient", "Non-Color")
        mat = _textured_material("Mixed", "ShaderNodeBsdfDiffuse", image, separate="Red")
        nodes, links = mat.node_tree.nodes, mat.node_tree.links
        diffuse = nodes["Diffuse BSDF"]
        diffuse.inputs["Color"].default_value = (0.8, 0.1, 0.1, 1.0)
        sep = nodes["Separate Color"]
        for link in list(links):
            if link.from_node == sep:
                links.remove(link)
        glossy = nodes.new("ShaderNodeBsdfGlossy")
        glossy.distribution = "GGX"
        glossy.inputs["Roughness"].default_value = 0.3
        dim = nodes.new("ShaderNodeBsdfDiffuse")
        dim.inputs["Color"].default_value = (0.1, 0.1, 0.3, 1.0)
        add = nodes.new("ShaderNodeAddShader")
        links.new(glossy.outputs[0], add.inputs[0])
        links.new(dim.outputs[0], add.inputs[1])
        mix = nodes.new("ShaderNodeMixShader")
        links.new(sep.outputs["Red"], mix.inputs["Fac"])
        links.new(diffuse.outputs[0], mix.inputs[1])
        links.new(add.outputs[0], mix.inputs[2])
        links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
        return mat

    scene = _plane_scene(fresh, make_material)
    reference, var_ref, dof = fresh.cycles_reference(scene, CYCLES_SAMPLES, BOUNCES)
    scene = _plane_scene(fresh, make_material)
    image, var_image = fresh.fast_lerp_render(scene, FAST_LERP_SAMPLES, BOUNCES, seed=5)
    warnings = fresh.session_module().LAST_RENDER.warnings
    assert not warnings, warnings
    assert_same_image(image, var_image, reference, var_ref, dof, label="textured mix")


def test_principled_metallic_between_0_and_1_or_textured_is_a_mix(fresh, extension):
    export = extension.addon.export
    fresh.empty_scene(8, 8)
    fresh.add_camera((0, -3, 2), (0, 0, 0))
    image = _image("metal_map", "gradient", "Non-Color")
    textured = _textured_material("Mapped", "ShaderNodeBsdfPrincipled", image, socket="Metallic",
                                  separate="Blue")  # fmt: skip
    partial = bpy.data.materials.new("Partial")
    partial.node_tree.nodes["Principled BSDF"].inputs["Metallic"].default_value = 0.3
    fresh.add_mesh_object("A", "plane", textured, smooth=False)
    fresh.add_mesh_object("B", "plane", partial, smooth=False, location=(3, 0, 0))
    out = export.export_scene(bpy.context.evaluated_depsgraph_get())
    m = {m["name"]: m for m in out.scene.materials}
    assert m["Partial"]["type"] == "mix" and m["Partial"]["factor"] == pytest.approx(0.3)
    assert (m["Partial"]["a"]["type"], m["Partial"]["b"]["type"]) == ("dielectric", "metal")
    assert m["Mapped"]["type"] == "mix" and m["Mapped"]["factor"]["channel"] == "b"
    assert not [w for w in out.warnings if "Metallic" in w], out.warnings
