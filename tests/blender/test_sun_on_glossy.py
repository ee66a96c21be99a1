"""A sun of 0.15 rad angular diameter behind a diffuse ball on a glossy (GGX) floor, its
highlight in view: FAST_LERP against Cycles, per-pixel statistics as test_physics.py. The
kernel side (NEE and BSDF-only sampling against the exact integral over the disk) is
tests/kernel/test_sun_disk_on_glossy.py."""

import math

import pytest
from stats import assert_same_image

from bench.scenes.bpy_scene import shader_node

BOUNCES = 2
CYCLES_SAMPLES = 128
FAST_LERP_SAMPLES = 1024
SIDE = 24


def _scene(fresh, roughness):
    scene = fresh.empty_scene(SIDE, SIDE)
    fresh.set_world(scene.world, (0.0, 0.0, 0.0), 0.0)
    ball = fresh.material("Ball", "diffuse", (0.8, 0.5, 0.3))
    fresh.add_mesh_object("Ball", "uv_sphere", ball, location=(0, 0, 0.7), radius=0.7,
                          segments=32, ring_count=16)  # fmt: skip
    floor = fresh.material("Floor", "glossy", (0.9, 0.9, 0.9), roughness)
    shader_node(floor).distribution = "GGX"
    fresh.add_mesh_object("Floor", "plane", floor, smooth=False, size=8.0)
    # toward the camera from 25 degrees to its left, 24 degrees above the horizon
    fresh.add_light(
        "SUN", (0, 0, 5), (math.radians(-65.8), 0, math.radians(25)), energy=3.0, angle=0.15
    )
    fresh.add_camera((0.0, -3.5, 1.6), (0.0, 0.0, 0.6), lens=35.0)
    return scene


@pytest.mark.parametrize("roughness", [0.1, 0.3])
def test_sun_disk_on_a_glossy_floor_matches_cycles(fresh, roughness):
    scene = _scene(fresh, roughness)
    reference, var_ref, dof = fresh.cycles_reference(scene, CYCLES_SAMPLES, BOUNCES)
    scene = _scene(fresh, roughness)
    image, var_image = fresh.fast_lerp_render(scene, FAST_LERP_SAMPLES, BOUNCES, seed=5)
    warnings = fresh.session_module().LAST_RENDER.warnings
    assert not warnings, warnings
    assert reference.max() > 1.0  # the highlight is in view
    assert_same_image(image, var_image, reference, var_ref, dof,
                      label=f"sun 0.15 rad, GGX {roughness}")  # fmt: skip
