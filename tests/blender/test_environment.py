"""An HDRI world made in the test (a float image, Linear Rec.709: a dim sky with a small
bright patch) through an Environment Texture behind a Mapping node's Z rotation, over a
diffuse ball on a diffuse or a glossy (GGX, roughness 0.3) floor: FAST_LERP against Cycles,
per-pixel statistics as test_physics.py, and the exporter's environment light. The glossy
floor failed in about 1% of pixels while the sampling table held texel values (rare light
samples beside the patch, where the bilinear lookup is bright and the table dim)."""

import math

import bpy
import numpy as np
import pytest
from stats import assert_same_image

from bench.scenes.bpy_scene import shader_node

BOUNCES = 2
CYCLES_SAMPLES = 128
FAST_LERP_SAMPLES = 2048
SIDE = 24


def _hdri(h=32, w=64):
    image = bpy.data.images.new("sky.exr", w, h, alpha=True, float_buffer=True)
    image.colorspace_settings.name = "Linear Rec.709"
    px = np.ones((h, w, 4), np.float32)
    px[..., :3] = [0.05, 0.07, 0.1]
    px[h - 8 : h - 4, 10:14, :3] = [40.0, 32.0, 25.0]
    image.pixels.foreach_set(px.reshape(-1))
    image.pack()
    return image


def _env_world(world, rotation, strength):
    nodes, links = world.node_tree.nodes, world.node_tree.links
    background = nodes.get("Background")
    env = nodes.new("ShaderNodeTexEnvironment")
    env.image = _hdri()
    mapping = nodes.new("ShaderNodeMapping")
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, rotation)
    coords = nodes.new("ShaderNodeTexCoord")
    links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
    links.new(mapping.outputs["Vector"], env.inputs["Vector"])
    links.new(env.outputs["Color"], background.inputs["Color"])
    background.inputs["Strength"].default_value = strength


ROTATION = math.radians(50)


def _scene(fresh, rotation=ROTATION, strength=1.5, floor="diffuse"):
    scene = fresh.empty_scene(SIDE, SIDE)
    _env_world(scene.world, rotation, strength)
    ball = fresh.material("Ball", "diffuse", (0.8, 0.5, 0.3))
    fresh.add_mesh_object("Ball", "uv_sphere", ball, location=(0, 0, 0.7), radius=0.7,
                          segments=32, ring_count=16)  # fmt: skip
    if floor == "glossy":
        mat = fresh.material("Floor", "glossy", (0.9, 0.9, 0.9), 0.3)
        shader_node(mat).distribution = "GGX"
    else:
        mat = fresh.material("Floor", "diffuse", (0.6, 0.6, 0.6))
    fresh.add_mesh_object("Floor", "plane", mat, smooth=False, size=6.0)
    fresh.add_camera((0.0, -3.5, 1.6), (0.0, 0.0, 0.6), lens=35.0)
    return scene


@pytest.mark.parametrize("floor", ["diffuse", "glossy"])
def test_hdri_world_matches_cycles(fresh, floor):
    scene = _scene(fresh, floor=floor)
    reference, var_ref, dof = fresh.cycles_reference(scene, CYCLES_SAMPLES, BOUNCES)
    scene = _scene(fresh, floor=floor)
    image, var_image = fresh.fast_lerp_render(scene, FAST_LERP_SAMPLES, BOUNCES, seed=3)
    warnings = fresh.session_module().LAST_RENDER.warnings
    assert not warnings, warnings
    assert reference.std() > 0.01
    assert_same_image(image, var_image, reference, var_ref, dof, label=f"HDRI world, {floor} floor")


def test_the_environment_light_is_exported_once_with_its_rotation(fresh, extension):
    _scene(fresh, rotation=math.radians(30), strength=2.0)
    out = extension.addon.export.export_scene(bpy.context.evaluated_depsgraph_get())
    world = out.scene.world
    assert world["strength"] == pytest.approx(2.0)
    assert world["rotation"] == pytest.approx(math.radians(30))
    assert out.scene.textures[world["texture"]].name == "sky.exr"
    assert out.scene.textures[world["texture"]].colorspace == "linear"
    assert len(out.scene.textures) == 1
