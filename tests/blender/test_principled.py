"""FAST_LERP against Cycles 5.0 on Principled BSDF layers and Multiscatter GGX.

A sphere on a dark floor under an area light and a dim blue world: the sphere carries a
Principled BSDF (the dielectric specular layer over the diffuse base at several IOR and
roughness values, Specular IOR Level and Tint, metallic 0.5, a metal, single-scatter
GGX), or a Multiscatter GGX Glossy BSDF. Cycles renders the same .blend; per-pixel
Welch tests (stats.assert_same_image, Sidak at 0.001) and the image means within 1%.
"""

import math

import bpy
import pytest
from stats import assert_same_image

BOUNCES = 3
CYCLES_SAMPLES = 128
FAST_LERP_SAMPLES = 1024
SIZE = 24

PRINCIPLED_CASES = {
    "ior1.5_rough0.3": {"IOR": 1.5, "Roughness": 0.3},
    "ior1.3_rough0.6": {"IOR": 1.3, "Roughness": 0.6},
    "ior2.2_rough0.1": {"IOR": 2.2, "Roughness": 0.1},
    "ior1.5_rough0.05_black": {"IOR": 1.5, "Roughness": 0.05, "Base Color": (0.02, 0.02, 0.02)},
    "level0.9_tint": {"IOR": 1.45, "Roughness": 0.4, "Specular IOR Level": 0.9,
                      "Specular Tint": (1.0, 0.6, 0.3)},
    "metallic0.5": {"Metallic": 0.5, "Roughness": 0.35},
    "metal_f82": {"Metallic": 1.0, "Roughness": 0.6, "Base Color": (0.95, 0.64, 0.54),
                  "Specular Tint": (0.9, 0.9, 1.0)},
    "single_scatter_ggx": {"Roughness": 0.7, "Metallic": 1.0, "distribution": "GGX"},
}  # fmt: skip


def principled_material(settings: dict):
    mat = bpy.data.materials.new("Principled")
    nodes = mat.node_tree.nodes
    node = nodes.get("Principled BSDF") or nodes.new("ShaderNodeBsdfPrincipled")
    output = nodes.get("Material Output")
    mat.node_tree.links.new(node.outputs[0], output.inputs["Surface"])
    node.inputs["Base Color"].default_value = (0.7, 0.25, 0.1, 1.0)
    for key, value in settings.items():
        if key == "distribution":
            node.distribution = value
        elif isinstance(value, tuple):
            node.inputs[key].default_value = (*value, 1.0)
        else:
            node.inputs[key].default_value = value
    return mat


def glossy_material(roughness: float):
    mat = bpy.data.materials.new("Glossy")
    nodes = mat.node_tree.nodes
    for node in list(nodes):
        if node.bl_idname != "ShaderNodeOutputMaterial":
            nodes.remove(node)
    node = nodes.new("ShaderNodeBsdfAnisotropic")
    node.distribution = "MULTI_GGX"
    node.inputs["Roughness"].default_value = roughness
    node.inputs["Color"].default_value = (0.9, 0.75, 0.5, 1.0)
    mat.node_tree.links.new(node.outputs[0], nodes["Material Output"].inputs["Surface"])
    return mat


def sphere_scene(fresh, make_material):
    """The test scene with the sphere's material from ``make_material()`` (made after the
    factory reset of empty_scene)."""
    scene = fresh.empty_scene(SIZE, SIZE)
    mat = make_material()
    floor = fresh.material("Floor", "diffuse", (0.25, 0.25, 0.25))
    fresh.add_mesh_object("Floor", "plane", floor, smooth=False, size=12.0)
    fresh.add_mesh_object("Ball", "uv_sphere", mat, location=(0.0, 0.0, 1.0), radius=1.0,
                          segments=64, ring_count=32)  # fmt: skip
    fresh.add_camera((0.0, -4.2, 2.4), (0.0, 0.0, 0.9), lens=45.0)
    fresh.add_light("AREA", (-1.5, -2.0, 4.0), (math.radians(30), math.radians(-20), 0),
                    energy=600.0, size=2.0, shape="RECTANGLE", size_y=1.5)  # fmt: skip
    fresh.set_world(scene.world, (0.3, 0.4, 0.6), 0.6)
    return scene


def _compare(fresh, scene, label):
    reference, var_ref, dof = fresh.cycles_reference(scene, CYCLES_SAMPLES, BOUNCES)
    image, var_image = fresh.fast_lerp_render(scene, FAST_LERP_SAMPLES, BOUNCES, seed=3)
    assert reference.mean() > 0.01, "the reference scene is black"
    assert_same_image(image, var_image, reference, var_ref, dof, label=label)


@pytest.mark.parametrize("case", PRINCIPLED_CASES)
def test_principled_layers_match_cycles(fresh, case):
    scene = sphere_scene(fresh, lambda: principled_material(PRINCIPLED_CASES[case]))
    _compare(fresh, scene, f"Principled {case}")


@pytest.mark.parametrize("roughness", [0.35, 0.8])
def test_multiscatter_glossy_matches_cycles(fresh, roughness):
    scene = sphere_scene(fresh, lambda: glossy_material(roughness))
    _compare(fresh, scene, f"Multiscatter GGX at roughness {roughness}")


def test_principled_renders_without_warnings_and_names_what_it_drops(fresh):
    from helpers import extension_module

    export = extension_module("export")
    scene = sphere_scene(fresh, lambda: principled_material({"IOR": 1.5, "Roughness": 0.3}))
    exported = export.export_scene(bpy.context.evaluated_depsgraph_get())
    assert exported.warnings == []
    kinds = {m["type"] for m in exported.scene.materials}
    assert "dielectric" in kinds
    node = bpy.data.materials["Principled"].node_tree.nodes["Principled BSDF"]
    node.inputs["Coat Weight"].default_value = 0.5
    node.inputs["Transmission Weight"].default_value = 0.2
    exported = export.export_scene(bpy.context.evaluated_depsgraph_get())
    text = " ".join(exported.warnings)
    assert "Coat Weight is not rendered" in text and "Transmission Weight" in text
    assert scene.render.resolution_x == SIZE


def test_the_fast_lerp_glossy_sampler_renders_principled_with_the_lerp_lobe(fresh):
    from helpers import extension_module

    export = extension_module("export")
    scene = sphere_scene(fresh, lambda: principled_material({"IOR": 1.5, "Roughness": 0.3}))
    scene.fast_lerp.glossy_sampler = "FAST_LERP"
    exported = export.export_scene(bpy.context.evaluated_depsgraph_get())
    ball = next(m for m in exported.scene.materials if m["type"] == "dielectric")
    material = extension_module("export.material")
    assert ball["smoothness"] == material.smoothness_for_roughness(0.3)
    assert 0.0 < ball["smoothness"] < 1.0
    image, _ = fresh.fast_lerp_render(scene, 64, BOUNCES, seed=1)
    assert image.mean() > 0.01


def _checker_image(size=4):
    import numpy as np

    image = bpy.data.images.new("emitter", size, size, alpha=True)
    image.colorspace_settings.name = "sRGB"
    i, j = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    px = np.ones((size, size, 4), np.float32)
    odd = ((i + j) % 2 == 1)[..., None]
    px[..., :3] = np.where(odd, [0.1, 0.3, 0.9], [0.95, 0.35, 0.05])
    image.pixels.foreach_set(px.reshape(-1))
    image.pack()
    return image


@pytest.mark.parametrize("shader", ["ShaderNodeEmission", "ShaderNodeBsdfPrincipled"])
def test_a_textured_emission_color_lights_the_scene_as_in_cycles(fresh, shader):
    # An emissive plane whose Emission Color is a checker image (Closest) above a grey
    # floor and the sphere, no other light: the floor's light and the visible emitter
    # carry the image (NEE reads the texel it samples).
    def emitter_material():
        mat = bpy.data.materials.new("Emitter")
        nodes, links = mat.node_tree.nodes, mat.node_tree.links
        for node in list(nodes):
            if node.bl_idname != "ShaderNodeOutputMaterial":
                nodes.remove(node)
        node = nodes.new(shader)
        tex = nodes.new("ShaderNodeTexImage")
        tex.image = _checker_image()
        tex.interpolation = "Closest"
        if shader == "ShaderNodeEmission":
            links.new(tex.outputs["Color"], node.inputs["Color"])
            node.inputs["Strength"].default_value = 8.0
        else:
            links.new(tex.outputs["Color"], node.inputs["Emission Color"])
            node.inputs["Emission Strength"].default_value = 8.0
            node.inputs["Base Color"].default_value = (0.05, 0.05, 0.05, 1.0)
        links.new(node.outputs[0], nodes["Material Output"].inputs["Surface"])
        return mat

    scene = sphere_scene(fresh, lambda: principled_material({"Roughness": 0.4}))
    for obj in [o for o in scene.objects if o.type == "LIGHT"]:
        bpy.data.objects.remove(obj)
    fresh.set_world(scene.world, (0.0, 0.0, 0.0), 1.0)
    plane = fresh.add_mesh_object("Emitter", "plane", emitter_material(), smooth=False,
                                  size=2.5, location=(-1.2, 1.0, 2.4))  # fmt: skip
    plane.rotation_euler = (math.radians(-35), math.radians(20), 0.0)
    from helpers import extension_module

    exported = extension_module("export").export_scene(bpy.context.evaluated_depsgraph_get())
    assert not [w for w in exported.warnings if "Emission" in w or "linked" in w]
    assert any("emission_color" in m for m in exported.scene.materials)
    _compare(fresh, scene, f"textured emission ({shader})")
