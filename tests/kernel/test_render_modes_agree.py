"""'paper' (BSDF sampling only) and 'nee' (next-event estimation with MIS)
converge to the same image on scenes lit by finite-size lights and the world.

The lights are large so that BSDF sampling alone hits them often enough for
the per-pixel means to be near normal (the Z-test's assumption)."""

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel.procedural import LIT_LIGHTS, lit_sphere_scene, quad
from stats import ALPHA, z_test_images

SPHERE_MATERIALS = {
    "lerp_0.5": {"type": "lerp", "color": [0.8, 0.5, 0.3], "smoothness": 0.5},
    "lerp_0.95": {"type": "lerp", "color": [0.9, 0.9, 0.9], "smoothness": 0.95},
    "ggx_0.4": {"type": "ggx", "color": [0.9, 0.8, 0.6], "roughness": 0.4},
}


CASES = [(m, li) for m in SPHERE_MATERIALS for li in LIT_LIGHTS]
PROBED = ("lerp_0.5", "lerp_0.95")  # lobes that draw extra BSDF samples of direct light


def paper_and_nee(prepared, alpha: float):
    """Renders ``prepared`` in both modes (independent seeds), asserts they agree per pixel at
    ``alpha``, and returns the paper-mode render."""
    a = fk.render(prepared, samples=16384, max_bounces=6, mode="paper", seed=1)
    b = fk.render(prepared, samples=1024, max_bounces=6, mode="nee", seed=2)
    res = z_test_images(
        a.combined[..., :3], a.variance, a.count[..., None],
        b.combined[..., :3], b.variance, b.count[..., None], alpha=alpha,
    )  # fmt: skip
    assert res.passed, f"paper and nee differ: {res.summary()}"
    return a


@pytest.mark.parametrize("material,lights", CASES)
def test_paper_and_nee_modes_converge_to_the_same_image(material, lights):
    prepared = fk.prepare(lit_sphere_scene(SPHERE_MATERIALS[material], lights))
    a = paper_and_nee(prepared, ALPHA / len(CASES))
    assert a.combined[..., :3].mean() > 1e-3, "the scene must be lit"


def env_and_emitter_scene(material: dict):
    """lit_sphere_scene's area light beside an emissive panel (light-sampled triangles)
    under a smooth environment map (light-sampled): the extra BSDF samples then trace
    every ray and gather all three, where with only analytic lights they trace none
    that meets no light."""
    scene = lit_sphere_scene(material, "area")
    glow = scene.add_material({"type": "emission", "color": [1.0, 0.8, 0.6], "strength": 3.0})
    v, i = quad(3.0, (-2.0, -1.0, 3.0))
    scene.add_mesh(v, i[:, ::-1].copy(), glow, name="panel")  # facing down
    sky = np.ones((8, 16, 4), np.float32)
    sky[..., :3] = np.linspace(0.2, 1.0, 8, dtype=np.float32)[:, None, None]
    scene.set_world([0, 0, 0], 0.5, texture=scene.add_texture(sky, "linear", "sky"))
    return scene


@pytest.mark.parametrize("material", PROBED)
def test_modes_agree_with_an_environment_map_and_an_emissive_mesh(material):
    prepared = fk.prepare(env_and_emitter_scene(SPHERE_MATERIALS[material]))
    paper_and_nee(prepared, ALPHA / len(PROBED))
