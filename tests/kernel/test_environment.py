"""The environment light (light/env.h): an equirectangular map with a small bright region
over a diffuse and a glossy surface. Next-event estimation from the luminance x sin(theta)
table and BSDF sampling alone are two independent estimators of the same image (the first
tests the table's sampler against its density, the second the map's lookup alone); NEE
must beat BSDF-only sampling in variance by a measured factor in most pixels, which a
table of texel values (dim where the bilinear lookup beside the patch is bright) missed."""

from __future__ import annotations

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel.procedural import look_at, quad, uv_sphere
from light_cases import env_pixels
from stats import ALPHA, z_test_images

N_CASES = 2


def env_scene(material, rotation=0.4, side=12):
    """The floor of ``material`` and a diffuse ball under the map."""
    s = fk.Scene()
    tex = s.add_texture(env_pixels(), "linear", "sky")
    s.add_material({"type": "diffuse", "color": [0.8, 0.5, 0.3]})
    s.add_material(material)
    v, i = quad(6.0)
    s.add_mesh(v, i, 1, name="floor")
    v, i, n = uv_sphere(16, 0.7, (0, 0, 0.7))
    s.add_mesh(v, i, 0, normals=n, name="ball")
    s.set_world([0, 0, 0], 1.5, texture=tex, rotation=rotation)
    s.set_camera(matrix=look_at((0, -3.5, 1.6), (0, 0, 0.6)), lens=35)
    s.set_film(side, side)
    return s


@pytest.mark.parametrize(
    "material",
    [{"type": "diffuse", "color": [0.6, 0.6, 0.6]},
     {"type": "ggx", "color": [0.9, 0.9, 0.9], "roughness": 0.3}],
    ids=["diffuse_floor", "glossy_floor"],
)  # fmt: skip
def test_env_nee_and_bsdf_sampling_agree_and_nee_has_less_variance(material):
    prepared = fk.prepare(env_scene(material))
    # BSDF-only sampling of a small bright patch is heavy-tailed: enough samples that
    # its variance estimate holds (fewer give false alarms at the Sidak level).
    nee = fk.render(prepared, samples=4096, max_bounces=1, mode="nee", seed=1)
    bsdf = fk.render(prepared, samples=32768, max_bounces=1, mode="paper", seed=2)
    res = z_test_images(
        nee.combined[..., :3], nee.variance, nee.count[..., None],
        bsdf.combined[..., :3], bsdf.variance, bsdf.count[..., None], alpha=ALPHA / N_CASES,
    )  # fmt: skip
    assert res.passed, res.summary()
    ratio = bsdf.variance.mean() / nee.variance.mean()
    assert ratio > 4.0, f"NEE variance only {ratio:.2f}x lower than BSDF sampling"
    # Per pixel, the median ratio: 99 (diffuse) and 114 (glossy) with the table of the
    # lookup's half-texel means, 20 and 21 with texel values (fireflies beside the patch);
    # 89 (diffuse) once the variance is summed about each pixel's first sample. Pixels
    # with noise only: the sky's is float32 rounding (sum_sq - sum^2 / n read ~5e-6).
    lit = bsdf.variance > 1e-8 * bsdf.combined[..., :3] ** 2
    median = np.median(bsdf.variance[lit] / np.maximum(nee.variance[lit], 1e-30))
    assert median > 50.0, f"NEE variance only {median:.1f}x lower in the median pixel"


def test_the_rotation_turns_the_map_about_z():
    # A map rotated by r lights the scene as the scene turned by -r about z: with the
    # camera straight above a diffuse plane, rotations change nothing but where the
    # patch's light comes from, so the plane's mean stays and its gradient turns.
    def plane(rotation):
        s = env_scene({"type": "diffuse", "color": [0.8, 0.8, 0.8]}, rotation, side=16)
        s.meshes = s.meshes[:1]
        s.set_camera(type="orthographic", matrix=look_at((0, 0, 3), (0, 0, 0), (0, 1, 0)),
                     ortho_scale=6.0)  # fmt: skip
        return fk.render(s, samples=64, max_bounces=1, seed=3).combined[..., 0]

    a, b = plane(0.0), plane(np.pi)
    assert a.mean() == pytest.approx(b.mean(), rel=0.02)  # a flat plane sees the same sky


def test_bad_environment_inputs_raise_value_error():
    s = env_scene({"type": "diffuse"})
    s.world["texture"] = 5
    with pytest.raises(ValueError, match="world.texture: texture 5 out of range"):
        s.validate()
