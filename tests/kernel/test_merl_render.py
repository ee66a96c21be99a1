"""The measured material in renders: a sphere whose material is a tabulated GGX renders
the image of the analytic GGX material it was made from, in both modes (NEE with MIS
from the tables' closed-form pdf, and BSDF sampling alone), within noise (per-pixel
Z-test) and the table's interpolation error (stated: the image means agree within 1%;
measured ~0.1-0.3%); a MERL file's path works as the material's BRDF and saves to and
loads from a scene file; bad BRDFs are ValueErrors naming the material and the file."""

from __future__ import annotations

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel import merl
from fastlerp_kernel.procedural import lit_sphere_scene
from stats import ALPHA, z_test_images

ROUGHNESS = (0.3, 0.6)  # GGX alpha = roughness^2 = 0.09, 0.36
COLOR = [0.9, 0.8, 0.6]
CASES = [(r, mode) for r in ROUGHNESS for mode in ("nee", "paper")]
INTERPOLATION_RTOL = 0.01  # image means, tabulated against analytic


@pytest.fixture(scope="module")
def tables():
    return {r: merl.make(merl.ggx(r * r)) for r in ROUGHNESS}


def render_pair(material_a, material_b, lights, mode, samples, size=12):
    out = []
    for i, m in enumerate((material_a, material_b)):
        prepared = fk.prepare(lit_sphere_scene(m, lights, size, size))
        out.append(fk.render(prepared, samples=samples, max_bounces=4, mode=mode, seed=40 + i))
    return out


def assert_same(a, b, n_tests, what):
    res = z_test_images(
        a.combined[..., :3], a.variance, a.count[..., None],
        b.combined[..., :3], b.variance, b.count[..., None],
        alpha=ALPHA / n_tests,
    )  # fmt: skip
    assert res.passed, f"{what}: {res.summary()}"
    ma, mb = a.combined[..., :3].mean(), b.combined[..., :3].mean()
    assert abs(ma - mb) < INTERPOLATION_RTOL * mb, f"{what}: image means {ma:.5f} vs {mb:.5f}"
    assert mb > 1e-2, "the scene must be lit"


@pytest.mark.parametrize(("roughness", "mode"), CASES)
def test_tabulated_ggx_renders_the_analytic_ggx(tables, roughness, mode):
    measured = {"type": "measured", "brdf": tables[roughness], "color": COLOR}
    analytic = {"type": "ggx", "roughness": roughness, "color": COLOR}
    a, b = render_pair(measured, analytic, "area", mode, 1024 if mode == "nee" else 4096)
    assert_same(a, b, len(CASES), f"roughness {roughness}, {mode}")


def test_table_colour_is_the_materials_colour(tables):
    """A white table times the material's colour renders as the coloured table (the
    chromaticity path of material_color): GGX tabulated with COLOR inside, colour 1."""
    inside = {"type": "measured", "brdf": merl.make(merl.ggx(0.36, color=COLOR))}
    outside = {"type": "measured", "brdf": tables[0.6], "color": COLOR}
    a, b = render_pair(inside, outside, "sun", "nee", 512)
    assert_same(a, b, 1, "colour in the table vs on the material")


def test_a_merl_file_renders_and_round_trips_through_a_scene_file(tmp_path, tables):
    path = tmp_path / "ggx.binary"
    merl.write(path, tables[0.3].table)
    scene = lit_sphere_scene({"type": "measured", "brdf": str(path)}, "sun", 6, 6)
    scene.save(tmp_path / "scene.npz")
    loaded = fk.Scene.load(tmp_path / "scene.npz")
    a = fk.render(fk.prepare(scene), samples=64, seed=3)
    b = fk.render(fk.prepare(loaded), samples=64, seed=3)
    assert np.array_equal(a.combined, b.combined)
    prepared = fk.prepare(scene)
    assert (
        prepared.core.measured_bytes
        == merl.MerlBRDF(tables[0.3].table).kernel_bytes[0]
        + (merl.MerlBRDF(tables[0.3].table).kernel_bytes[1])
    )


def test_bad_brdfs_name_the_material_and_the_file(tmp_path, tables):
    scene = fk.Scene()
    with pytest.raises(ValueError, match=r"materials\[0\]\.brdf must be a fastlerp_kernel"):
        scene.add_material({"type": "measured"})
    (tmp_path / "cut.binary").write_bytes(b"\x5a\0\0\0\x5a\0\0\0\xb4\0\0\0" + b"\0" * 80)
    with pytest.raises(
        ValueError, match=r"materials\[0\]\.brdf: MERL file .*cut\.binary.*truncated"
    ):
        scene.add_material({"type": "measured", "brdf": tmp_path / "cut.binary"})
    in_memory = lit_sphere_scene({"type": "measured", "brdf": tables[0.3]}, "sun", 4, 4)
    with pytest.raises(ValueError, match="made in memory cannot be saved"):
        in_memory.save(tmp_path / "x.npz")
