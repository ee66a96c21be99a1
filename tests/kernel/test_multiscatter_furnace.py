"""White furnace of Multiscatter GGX: a white Glossy BSDF (and a white Principled metal)
under a white world of radiance 1 reflects all of it at every roughness and incidence,
as Cycles' energy compensation does (0.9996-1.0007); single-scattering GGX loses energy
as the roughness grows (the control), and Principled's layers conserve energy."""

import math

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel.procedural import look_at, quad
from stats import ALPHA, z_test_images

ROUGHNESS = (0.2, 0.5, 0.8, 1.0)
INCIDENCE = (0.0, 60.0, 80.0)  # degrees from the normal
SAMPLES = 1024
N_CASES = len(ROUGHNESS) * len(INCIDENCE)


def furnace(material: dict, incidence_deg: float, size: int = 12) -> fk.Scene:
    """A large plane z = 0 filling an orthographic view at ``incidence_deg`` from its
    normal, under a white world of radiance 1: with one bounce a pixel's expected value
    is the material's directional albedo at that incidence."""
    scene = fk.Scene()
    scene.add_material(material)
    v, idx = quad(200.0)
    scene.add_mesh(v, idx, 0, name="plane")
    scene.set_world([1.0, 1.0, 1.0], 1.0)
    t = math.radians(incidence_deg)
    eye = (0.0, -10.0 * math.sin(t), 10.0 * math.cos(t))
    up = (0, 1, 0) if incidence_deg == 0.0 else (0, 0, 1)
    scene.set_camera(type="orthographic", matrix=look_at(eye, (0, 0, 0), up), ortho_scale=1.0)
    scene.set_film(size, size)
    return scene


def albedo(material: dict, incidence_deg: float, samples: int = SAMPLES, seed: int = 3):
    r = fk.render(furnace(material, incidence_deg), samples=samples, max_bounces=0, seed=seed)
    return r


@pytest.mark.parametrize("roughness", ROUGHNESS)
@pytest.mark.parametrize("incidence", INCIDENCE)
def test_white_multiscatter_ggx_reflects_all_of_a_white_world(roughness, incidence):
    mat = {"type": "ggx", "color": [1, 1, 1], "roughness": roughness, "multiscatter": True}
    r = albedo(mat, incidence)
    rgb = r.combined[..., :3]
    res = z_test_images(
        rgb, r.variance, r.count[..., None], 1.0, 0.0, 1, alpha=ALPHA / N_CASES
    )  # fmt: skip
    assert res.passed, f"roughness {roughness}, {incidence} deg: {res.summary()}"
    assert abs(rgb.mean() - 1.0) < 2e-3, (roughness, incidence, rgb.mean())


@pytest.mark.parametrize("roughness", (0.5, 1.0))
def test_single_scattering_ggx_loses_energy_the_compensation_puts_back(roughness):
    single = albedo({"type": "ggx", "color": [1, 1, 1], "roughness": roughness}, 60.0)
    multi = albedo({"type": "ggx", "color": [1, 1, 1], "roughness": roughness,
                    "multiscatter": True}, 60.0)  # fmt: skip
    lost = 1.0 - single.combined[..., :3].mean()
    assert lost > (0.05 if roughness == 0.5 else 0.3), lost
    assert abs(multi.combined[..., :3].mean() - 1.0) < 0.1 * lost


@pytest.mark.parametrize("roughness", (0.3, 0.8))
def test_a_white_principled_metal_reflects_all_of_a_white_world(roughness):
    mat = {"type": "metal", "color": [1, 1, 1], "roughness": roughness}
    r = albedo(mat, 60.0)
    assert abs(r.combined[..., :3].mean() - 1.0) < 2e-3, r.combined[..., :3].mean()


@pytest.mark.parametrize("ior", (1.1, 1.5, 2.5))
@pytest.mark.parametrize("roughness", (0.1, 0.5, 1.0))
def test_principled_layers_reflect_at_most_the_white_world(ior, roughness):
    # A white base under the specular layer: the layering keeps the sum within the
    # energy that arrives (it loses what the layering estimate over-counts), and far
    # above the base alone.
    mat = {"type": "dielectric", "color": [1, 1, 1], "roughness": roughness, "ior": ior}
    for incidence in (0.0, 75.0):
        a = albedo(mat, incidence, samples=512).combined[..., :3].mean()
        assert 0.9 < a < 1.0 + 3e-3, (ior, roughness, incidence, a)


def test_the_dielectric_layer_brightens_toward_grazing_on_a_black_base():
    # Fresnel: a black base shows only the specular layer, whose albedo rises from about
    # F0 = 0.04 at normal incidence toward 1 at grazing.
    mat = {"type": "dielectric", "color": [0, 0, 0], "roughness": 0.3, "ior": 1.5}
    normal = albedo(mat, 0.0).combined[..., :3].mean()
    grazing = albedo(mat, 80.0).combined[..., :3].mean()
    assert 0.035 < normal < 0.06, normal
    assert grazing > 0.25, grazing
    assert np.isfinite([normal, grazing]).all()
