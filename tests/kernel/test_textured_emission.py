"""A textured Emission Color: an emissive quad whose colour is an image lights a floor.
Next-event estimation reads the texel at the point it samples, so NEE and BSDF-only
sampling converge to the same image; a uniform image equals a constant emission;
the camera sees the image on the emitter; bad inputs are ValueErrors."""

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel.procedural import checker_image, look_at, quad
from stats import ALPHA, z_test_images

N_TESTS = 3


def lit_floor(emission: dict, pixels=None, size: int = 12) -> fk.Scene:
    """A grey floor z = 0 under a 2.5 m emissive quad at z = 1 tilted toward the camera,
    large enough that BSDF sampling alone finds it from every pixel."""
    scene = fk.Scene()
    if pixels is not None:
        scene.add_texture(pixels, "srgb", name="emitter image")
    floor = scene.add_material({"type": "diffuse", "color": [0.7, 0.7, 0.7]})
    light = scene.add_material(emission)
    v, idx = quad(12.0)  # beyond the view: no pixel covers the floor's edge
    scene.add_mesh(v, idx, floor, name="floor")
    v, idx = quad(2.5)
    c, s = np.cos(0.5), np.sin(0.5)  # tilted 0.5 rad about x, facing -y and down
    rot = np.array([[1, 0, 0], [0, c, -s], [0, s, c]], np.float32)
    corners = v @ rot.T + np.array([0.0, 0.6, 1.0], np.float32)
    scene.add_mesh(corners, idx, light, uvs=v[:, :2] + 0.5, name="emitter")
    scene.set_camera(type="perspective", matrix=look_at((0, -3.0, 1.2), (0, 0.3, 0.3)), lens=35.0)
    scene.set_film(size, size)
    return scene


def _checker():
    return checker_image(2, colors=((250, 60, 20), (20, 40, 120)))


def _agree(a, b, label):
    res = z_test_images(
        a.combined[..., :3], a.variance, a.count[..., None],
        b.combined[..., :3], b.variance, b.count[..., None], alpha=ALPHA / N_TESTS,
    )  # fmt: skip
    assert res.passed, f"{label}: {res.summary()}"


def test_nee_and_bsdf_sampling_agree_on_a_textured_emitter():
    emitter = {"type": "emission", "color": [1, 1, 1], "strength": 6.0,
               "emission_color": {"texture": 0, "interpolation": "closest"}}  # fmt: skip
    scene = fk.prepare(lit_floor(emitter, _checker()))
    nee = fk.render(scene, samples=1024, max_bounces=1, mode="nee", seed=1)
    paper = fk.render(scene, samples=4096, max_bounces=1, mode="paper", seed=2)
    _agree(nee, paper, "NEE against BSDF sampling")
    # and the lighting is the texture's, not the constant's: a white emitter of the same
    # strength is brighter on the floor (the checker's mean is below 1)
    white = dict(emitter)
    white.pop("emission_color")
    bright = fk.render(lit_floor(white, _checker()), samples=256, max_bounces=1, seed=1)
    assert bright.combined[..., :3].mean() > 1.3 * nee.combined[..., :3].mean()


def test_a_uniform_image_equals_a_constant_emission():
    grey = np.full((2, 2, 4), 255, np.uint8)
    grey[..., :3] = (188, 188, 188)  # sRGB 188 = linear 0.5
    textured = {"type": "dielectric", "color": [0.1, 0.1, 0.1], "roughness": 0.5,
                "emission": [4.0, 4.0, 4.0], "emission_color": {"texture": 0}}  # fmt: skip
    constant = {"type": "dielectric", "color": [0.1, 0.1, 0.1], "roughness": 0.5,
                "emission": [4.0 * _srgb(188 / 255)] * 3}  # fmt: skip
    a = fk.render(lit_floor(textured, grey), samples=1024, max_bounces=2, seed=3)
    b = fk.render(lit_floor(constant, grey), samples=1024, max_bounces=2, seed=4)
    _agree(a, b, "uniform image against constant emission")


def _srgb(c: float) -> float:
    return c / 12.92 if c < 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def test_the_camera_sees_the_image_on_the_emitter():
    emitter = {"type": "emission", "color": [1, 1, 1], "strength": 1.0,
               "emission_color": {"texture": 0, "interpolation": "closest"}}  # fmt: skip
    r = fk.render(lit_floor(emitter, _checker(), size=24), samples=64, max_bounces=0, seed=5)
    rgb = r.combined[..., :3]
    reddish = (rgb[..., 0] > 0.8) & (rgb[..., 2] < 0.1)  # 250, 60, 20 in sRGB
    bluish = (rgb[..., 2] > 0.15) & (rgb[..., 0] < 0.05)  # 20, 40, 120
    assert reddish.sum() >= 4 and bluish.sum() >= 4, (reddish.sum(), bluish.sum())


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"type": "mix", "factor": 0.5, "a": {"type": "emission", "emission_color": {"texture": 0}},
          "b": {"type": "diffuse"}}, "top-level material only"),
        ({"type": "diffuse", "emission": [1, 1, 1], "emission_color": [1, 0, 0]},
         "emission_color must be a texture input dict"),
        ({"type": "diffuse", "emission_color": {"texture": 3}}, "texture"),
    ],
)  # fmt: skip
def test_bad_textured_emission_is_a_value_error(bad, match):
    scene = lit_floor({"type": "diffuse"}, _checker())
    with pytest.raises(ValueError, match=match):
        scene.add_material(bad)
        scene.meshes[0].material[:] = 2
        scene.validate()
