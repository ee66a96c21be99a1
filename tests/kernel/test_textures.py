"""Image textures in the kernel: a diffuse plane under a white world of radiance 1
reflects exactly its albedo, so each pixel's expectation is the texture's mean over
the pixel's footprint, computed here in numpy from Cycles' lookup rules (texel
centres at (i + 1/2) / n, bilinear or closest, repeat / extend / clip, sRGB bytes
decoded after filtering). Bad texture input is a ValueError naming it."""

from __future__ import annotations

import io
import json

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel.procedural import checker_image, quad, textured_plane_scene
from stats import ALPHA, z_test_images

N_CASES = 8  # the statistical tests of this module share ALPHA
SIDE = 16  # pixels


def _srgb_to_linear(c):
    c = np.asarray(c, np.float64)
    return np.where(c < 0.04045, np.maximum(c, 0) / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _texel(px, x, y, extension):
    h, w = px.shape[:2]
    if extension == "clip":
        inside = (x >= 0) & (y >= 0) & (x < w) & (y < h)
        out = px[np.clip(y, 0, h - 1), np.clip(x, 0, w - 1)].astype(np.float64)
        return np.where(inside[..., None], out, 0.0)
    if extension == "extend":
        return px[np.clip(y, 0, h - 1), np.clip(x, 0, w - 1)].astype(np.float64)
    return px[y % h, x % w].astype(np.float64)


def lookup(px, u, v, interpolation="linear", extension="repeat"):
    """Cycles' image texture lookup of (h, w, 4) pixels in [0, 1] at arrays u, v."""
    h, w = px.shape[:2]
    if interpolation == "closest":
        c = _texel(px, np.floor(u * w).astype(int), np.floor(v * h).astype(int), extension)
        if extension == "clip":
            outside = (u < 0) | (v < 0) | (u > 1) | (v > 1)
            c = np.where(outside[..., None], 0.0, c)
        return c
    x, y = u * w - 0.5, v * h - 0.5
    fx, fy = np.floor(x), np.floor(y)
    tx, ty = (x - fx)[..., None], (y - fy)[..., None]
    ix, iy = fx.astype(int), fy.astype(int)
    c00, c10 = _texel(px, ix, iy, extension), _texel(px, ix + 1, iy, extension)
    c01, c11 = _texel(px, ix, iy + 1, extension), _texel(px, ix + 1, iy + 1, extension)
    return (c00 * (1 - tx) + c10 * tx) * (1 - ty) + (c01 * (1 - tx) + c11 * tx) * ty


def expected_image(px01, srgb, mapping, interpolation, extension, side=SIDE, sub=32):
    """The pixel-footprint mean of the texture (row 0 at the top), supersampled."""
    s = (np.arange(side * sub) + 0.5) / (side * sub)
    u, v = np.meshgrid(s, 1.0 - s)  # image row 0 is the top: v = 1
    m = np.asarray(mapping)
    mu = m[0, 0] * u + m[0, 1] * v + m[0, 3]
    mv = m[1, 0] * u + m[1, 1] * v + m[1, 3]
    c = lookup(px01, mu, mv, interpolation, extension)[..., :3]
    if srgb:
        c = _srgb_to_linear(c)
    return c.reshape(side, sub, side, sub, 3).mean(axis=(1, 3))


GRADIENT = np.zeros((4, 6, 4), np.uint8)
GRADIENT[..., 0] = np.linspace(10, 250, 6, dtype=np.uint8)[None, :]
GRADIENT[..., 1] = np.linspace(240, 30, 4, dtype=np.uint8)[:, None]
GRADIENT[..., 2] = 128
GRADIENT[..., 3] = 255
IDENTITY = [[1, 0, 0, 0], [0, 1, 0, 0]]
SCALED = [[2.5, 0, 0, -0.7], [0, 1.5, 0, -0.2]]  # Mapping: scale and location
CASES = [
    ("checker_srgb_closest", checker_image(4), "srgb", IDENTITY, "closest", "repeat"),
    ("checker_noncolor_closest", checker_image(4), "non-color", IDENTITY, "closest", "repeat"),
    ("gradient_srgb_linear", GRADIENT, "srgb", IDENTITY, "linear", "repeat"),
    ("gradient_noncolor_linear", GRADIENT, "non-color", IDENTITY, "linear", "repeat"),
    ("gradient_repeat_mapped", GRADIENT, "non-color", SCALED, "linear", "repeat"),
    ("gradient_extend_mapped", GRADIENT, "non-color", SCALED, "linear", "extend"),
    ("gradient_clip_mapped", GRADIENT, "non-color", SCALED, "linear", "clip"),
    ("checker_float_srgb", checker_image(4, np.float32), "srgb", SCALED, "closest", "clip"),
]
assert len(CASES) == N_CASES


def textured_scene(px, colorspace, mapping, interpolation, extension):
    tex = {
        "texture": 0,
        "mapping": mapping,
        "interpolation": interpolation,
        "extension": extension,
    }
    return textured_plane_scene({"type": "diffuse", "color": tex}, px, colorspace, SIDE, SIDE)


@pytest.mark.parametrize("name,px,colorspace,mapping,interpolation,extension", CASES)
def test_textured_diffuse_plane_renders_the_texture_mean_over_each_pixel(
    name, px, colorspace, mapping, interpolation, extension
):
    scene = textured_scene(px, colorspace, mapping, interpolation, extension)
    r = fk.render(scene, samples=256, max_bounces=1, seed=3)
    px01 = px / 255.0 if px.dtype == np.uint8 else px.astype(np.float64)
    # float sRGB images are decoded before filtering (closest here: the same)
    want = expected_image(px01, colorspace == "srgb", mapping, interpolation, extension)
    # the expectation's own error (supersampling) is far below the render noise
    res = z_test_images(
        r.combined[..., :3], r.variance + 1e-10, r.count[..., None], want, 0.0, 1,
        alpha=ALPHA / N_CASES,
    )  # fmt: skip
    assert res.passed, f"{name}: {res.summary()}"
    assert abs(r.combined[..., :3].mean() - want.mean()) < 0.01 * want.mean(), name


def test_a_texture_channel_drives_the_glossy_roughness():
    # Roughness 0 (mirror: the white world) on the left half, 1 on the right: a
    # Glossy plane under a white world is white where smooth and darker where rough
    # (single-scatter GGX loses energy), so the two halves differ as the map says.
    px = np.zeros((1, 2, 4), np.uint8)
    px[0, 1, 1] = 255  # green channel: 0 left, 1 right
    px[..., 3] = 255
    tex = {"texture": 0, "channel": "g", "interpolation": "closest"}
    scene = textured_plane_scene(
        {"type": "ggx", "color": [1, 1, 1], "roughness": tex}, px, "non-color", 8, 8
    )
    r = fk.render(scene, samples=256, max_bounces=1, seed=1)
    left, right = r.combined[:, :4, 0].mean(), r.combined[:, 4:, 0].mean()
    assert abs(left - 1.0) < 1e-3, left
    assert right < 0.97, right


def test_a_texture_inputs_factor_multiplies_its_value():
    # glTF's colour and roughness factors (Multiply nodes after the image): a white
    # texture times (0.5, 0.25, 1) under a white world, and a roughness texture of 1
    # times 0 (a mirror: the white world) against the same texture alone (rough: darker).
    white = np.full((2, 2, 4), 255, np.uint8)
    tinted = {"texture": 0, "interpolation": "closest", "factor": [0.5, 0.25, 1.0]}
    r = fk.render(textured_plane_scene({"type": "diffuse", "color": tinted}, white,
                                       "non-color", 4, 4), samples=16, max_bounces=1)  # fmt: skip
    np.testing.assert_allclose(r.combined[..., :3].mean(axis=(0, 1)), [0.5, 0.25, 1.0], rtol=1e-4)
    rough = {"texture": 0, "channel": "g", "interpolation": "closest"}
    images = []
    for factor in (None, 0.0):
        tex = dict(rough) if factor is None else dict(rough, factor=factor)
        scene = textured_plane_scene({"type": "ggx", "color": [1, 1, 1], "roughness": tex},
                                     white, "non-color", 4, 4)  # fmt: skip
        images.append(fk.render(scene, samples=64, max_bounces=1, seed=2).combined[..., 0].mean())
    assert images[0] < 0.97 and abs(images[1] - 1.0) < 1e-3, images
    with pytest.raises(ValueError, match="normal_map.factor: this texture input takes no factor"):
        fk.Scene().add_material({"type": "diffuse",
                                 "normal_map": {"texture": 0, "factor": 2.0}})  # fmt: skip
    with pytest.raises(ValueError, match=r"color.factor: colour"):
        fk.Scene().add_material({"type": "diffuse", "color": {"texture": 0, "factor": -1.0}})


def test_a_mesh_without_uvs_reads_the_texture_at_the_origin():
    scene = textured_scene(checker_image(4), "non-color", IDENTITY, "closest", "repeat")
    scene.meshes[0].uvs = None
    r = fk.render(scene, samples=4, max_bounces=1)
    np.testing.assert_allclose(
        r.combined[..., :3],
        np.broadcast_to([230 / 255, 40 / 255, 20 / 255], (SIDE, SIDE, 3)),
        atol=2e-3,
    )


def test_prepared_scene_reports_texture_memory():
    scene = textured_scene(checker_image(8), "srgb", IDENTITY, "linear", "repeat")
    assert fk.prepare(scene).core.texture_bytes >= 8 * 8 * 4


@pytest.mark.parametrize(
    "pixels,match",
    [
        (np.zeros((0, 4, 4), np.uint8), "empty"),
        (np.zeros((4, 4, 3), np.uint8), r"\(h, w, 4\)"),
        (np.full((2, 2, 4), np.nan, np.float32), "non-finite"),
    ],
)
def test_bad_images_raise_value_error_naming_them(pixels, match):
    with pytest.raises(ValueError, match=match):
        fk.Scene().add_texture(pixels, "non-color", name="bad.exr")


def test_bad_texture_inputs_raise_value_error():
    scene = textured_scene(checker_image(4), "srgb", IDENTITY, "linear", "repeat")
    scene.materials[0]["color"]["texture"] = 3
    with pytest.raises(ValueError, match=r"texture 3 out of range"):
        scene.validate()
    with pytest.raises(ValueError, match="colorspace"):
        fk.Scene().add_texture(checker_image(2), "ACEScg")
    with pytest.raises(ValueError, match="extension"):
        fk.Scene().add_material({"type": "diffuse", "color": {"texture": 0, "extension": "mirror"}})
    with pytest.raises(ValueError, match="takes no texture"):
        fk.Scene().add_material({"type": "emission", "color": {"texture": 0}})


def test_textured_scene_file_round_trips_and_version_1_files_still_load(tmp_path):
    scene = textured_scene(GRADIENT, "srgb", SCALED, "linear", "extend")
    scene.save(tmp_path / "t.npz")
    loaded = fk.Scene.load(tmp_path / "t.npz")
    np.testing.assert_array_equal(loaded.textures[0].pixels, GRADIENT)
    np.testing.assert_array_equal(loaded.meshes[0].uvs, scene.meshes[0].uvs)
    a = fk.render(scene, samples=8, seed=2).combined
    b = fk.render(loaded, samples=8, seed=2).combined
    np.testing.assert_array_equal(a, b)
    # a version-1 file: no textures, no uvs

    plain = fk.Scene()
    plain.materials = [{"type": "diffuse", "color": [0.5, 0.5, 0.5]}]
    plain.add_mesh(*quad(), 0)
    plain.set_camera(matrix=np.eye(4).tolist())
    plain.save(tmp_path / "v2.npz")
    with np.load(tmp_path / "v2.npz") as npz:
        arrays = {k: npz[k] for k in npz.files}
    doc = json.loads(arrays["scene.json"].tobytes())
    doc["version"] = 1
    del doc["textures"]
    arrays["scene.json"] = np.frombuffer(json.dumps(doc).encode(), np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    (tmp_path / "v1.npz").write_bytes(buf.getvalue())
    assert fk.Scene.load(tmp_path / "v1.npz").textures == []
    doc["version"] = 99
    arrays["scene.json"] = np.frombuffer(json.dumps(doc).encode(), np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    (tmp_path / "v99.npz").write_bytes(buf.getvalue())
    with pytest.raises(ValueError, match="format version 99"):
        fk.Scene.load(tmp_path / "v99.npz")


# A diffuse lobe: the Diffuse BSDF, and a Principled's diffuse base (its specular layer off
# by Specular IOR Level 0), which Cycles' bump shadowing weighs as a Diffuse BSDF.
DIFFUSE_LOBES = {"diffuse": {"type": "diffuse"},
                 "principled_base": {"type": "dielectric", "specular_ior_level": 0.0}}  # fmt: skip


@pytest.mark.parametrize("mirrored", [False, True], ids=["uv", "uv_mirrored"])
@pytest.mark.parametrize("strength", [1.0, 0.5])
@pytest.mark.parametrize("lobe", list(DIFFUSE_LOBES))
def test_normal_map_tilts_the_diffuse_shading_normal_as_blenders_normal_map_node(
    mirrored, strength, lobe
):
    # A constant tangent-space normal (sin 30, 0, cos 30) on a plane lit by a sun of
    # irradiance E: radiance albedo E / pi max(0, n'.l) G1, n' built on the tangent
    # dp/du (mirrored uvs flip it and the bitangent sign keeps the map's y) and
    # blended toward the geometric normal by the strength, as Cycles. The Principled
    # base lacked G1 (shadowing weighed the Diffuse BSDF alone): 1.5% too bright here.
    tilt = np.radians(30)
    px = np.zeros((1, 1, 4), np.uint8)
    px[0, 0] = [
        round(255 * (0.5 + 0.5 * np.sin(tilt))),
        128,
        round(255 * (0.5 + 0.5 * np.cos(tilt))),
        255,
    ]
    c = px[0, 0, :3] / 255.0 * 2 - 1
    scene = textured_plane_scene(
        dict(DIFFUSE_LOBES[lobe], color=[0.8, 0.8, 0.8],
             normal_map={"texture": 0, "interpolation": "closest", "strength": strength}),
        px, "non-color", 4, 4,
    )  # fmt: skip
    if mirrored:
        scene.meshes[0].uvs[:, 0] = 1.0 - scene.meshes[0].uvs[:, 0]
    scene.set_world([0.0, 0.0, 0.0])
    light = np.array([np.sin(np.radians(50)), 0.2, np.cos(np.radians(50))])
    light /= np.linalg.norm(light)
    scene.add_light({"type": "sun", "direction": (-light).tolist(), "strength": 3.0, "angle": 0.0})
    r = fk.render(scene, samples=16, max_bounces=0)
    tangent = np.array([-1.0 if mirrored else 1.0, 0, 0])
    n = c[0] * tangent + c[1] * np.array([0, 1.0, 0]) + c[2] * np.array([0, 0, 1.0])
    n /= np.linalg.norm(n)
    n = np.array([0, 0, 1.0]) + (n - np.array([0, 0, 1.0])) * strength
    n /= np.linalg.norm(n)
    # Cycles' bump shadowing of a diffuse lobe: GGX G1 at the light, alpha^2 = tan^2(n') / 8
    alpha2 = min(1.0, 0.125 * (1 / n[2] ** 2 - 1))
    g1 = 2 / (1 + np.sqrt(1 + alpha2 * (1 / light[2] ** 2 - 1)))
    want = 0.8 * 3.0 / np.pi * max(0.0, float(n @ light)) * g1
    np.testing.assert_allclose(r.combined[..., :3], want, rtol=2e-3)
    flat = 0.8 * 3.0 / np.pi * light[2]
    assert abs(want - flat) > 0.05 * flat, "the map must change the shading"


def test_a_normal_mapped_principled_dielectric_renders_alike_with_and_without_nee():
    # The bump shadowing of a dielectric's base and the sign test of its specular
    # layer, in NEE (each lobe's part of f) and in BSDF sampling (the lobe drawn):
    # the two estimators of one image agree.
    px = np.zeros((8, 8, 4), np.uint8)
    x = (np.arange(8) + 0.5) / 8
    px[..., 0] = np.round(255 * (0.5 + 0.4 * np.sin(2 * np.pi * x)))[None, :]
    px[..., 1], px[..., 2], px[..., 3] = 128, 230, 255
    scene = textured_plane_scene(
        {"type": "dielectric", "color": [0.7, 0.6, 0.5], "roughness": 0.4,
         "normal_map": {"texture": 0, "strength": 1.0}}, px, "non-color", 8, 8,
    )  # fmt: skip
    scene.set_world([0.2, 0.2, 0.2])
    scene.add_light({"type": "sun", "direction": [-0.6, 0.2, -0.77], "strength": 3.0,
                     "angle": 0.3})  # fmt: skip
    prepared = fk.prepare(scene)
    nee = fk.render(prepared, samples=1024, max_bounces=1, mode="nee", seed=1)
    bsdf = fk.render(prepared, samples=8192, max_bounces=1, mode="paper", seed=2)
    res = z_test_images(nee.combined[..., :3], nee.variance, nee.count[..., None],
                        bsdf.combined[..., :3], bsdf.variance, bsdf.count[..., None])  # fmt: skip
    assert res.passed, res.summary()


def test_an_8k_image_renders_and_its_memory_is_reported():
    px = np.zeros((8192, 8192, 4), np.uint8)
    px[:4096, :, 0] = 255  # the lower half (v < 1/2) red
    px[..., 3] = 255
    scene = textured_scene(px, "non-color", IDENTITY, "closest", "repeat")
    prepared = fk.prepare(scene)
    assert prepared.core.texture_bytes >= 8192 * 8192 * 4
    r = fk.render(prepared, samples=1, max_bounces=1)
    assert r.combined[-1, 0, 0] == pytest.approx(1.0, abs=1e-3)  # bottom row: red
    assert r.combined[0, 0, 0] == pytest.approx(0.0, abs=1e-3)
