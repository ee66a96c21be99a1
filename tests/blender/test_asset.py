"""A textured asset made in the test (bench/scenes/asset_scene.py: Principled BSDFs fed by
generated base colour, packed occlusion-roughness-metallic and normal-map images) written
with Blender's glTF and USD exporters and imported into a fresh file as a user would: the
import has no camera and both engines say so; once staged (an HDRI world, an area light, a
camera) it exports with no warning, with the importers' Multiply nodes as texture factors
and the normal maps on both Principled layers, and FAST_LERP renders it as Cycles does."""

import bpy
import numpy as np
import pytest
from stats import assert_same_image

from bench.scenes import asset_scene

BOUNCES = 3
CYCLES_SAMPLES = 64
FAST_LERP_SAMPLES = 1024


@pytest.fixture(scope="module")
def asset_files(tmp_path_factory):
    """{format: path} of the asset written once for the module."""
    return asset_scene.export_asset(str(tmp_path_factory.mktemp("asset")))


def _exported(extension):
    return extension.addon.export.export_scene(bpy.context.evaluated_depsgraph_get())


@pytest.mark.parametrize("engine", ["CYCLES", "FAST_LERP"])
def test_an_import_without_a_camera_is_refused_by_both_engines_alike(fresh, asset_files, engine):
    scene = asset_scene.import_asset(asset_files["gltf"])
    assert scene.camera is None
    scene.render.engine = engine
    scene.render.resolution_x = scene.render.resolution_y = 8
    with pytest.raises(RuntimeError, match="Cannot render, no camera"):
        bpy.ops.render.render()


def test_the_exporter_names_the_missing_camera(fresh, extension, asset_files):
    asset_scene.import_asset(asset_files["usd"])
    with pytest.raises(ValueError, match="the scene has no active camera"):
        _exported(extension)


def _leaves(m: dict):
    if m["type"] in ("mix", "add"):
        yield from _leaves(m["a"])
        yield from _leaves(m["b"])
    else:
        yield m


@pytest.mark.parametrize("fmt", asset_scene.FORMATS)
def test_the_imported_asset_exports_every_input_without_a_warning(fresh, extension, asset_files,
                                                                   fmt):  # fmt: skip
    scene = asset_scene.import_asset(asset_files[fmt])
    asset_scene.stage(scene, 16, 12)
    out = _exported(extension)
    assert out.warnings == []
    materials = {m["name"]: m for m in out.scene.materials}
    assert set(materials) == set(asset_scene.MATERIALS)
    for name, m in materials.items():
        assert m["type"] == "mix" and m["factor"]["channel"] == "b"  # textured Metallic
        for leaf in _leaves(m):
            assert leaf["color"]["channel"] == "rgb"
            assert ("normal_map" in leaf) == (name != "Brass")  # on both layers
    assert materials["Brass"]["b"]["roughness"]["channel"] == "g"
    paint = materials["Paint"]["a"]["color"]
    if fmt == "gltf":  # baseColorFactor and roughnessFactor came back as Multiply nodes
        np.testing.assert_allclose(paint["factor"], [0.9, 0.85, 0.8], rtol=1e-5)
        assert materials["Paint"]["b"]["roughness"]["factor"] == pytest.approx(0.9)
    else:  # USD's preview surface does not carry them
        assert "factor" not in paint
    # each image once: the asset's eight and the sky
    assert len(out.scene.textures) == 9


@pytest.mark.parametrize("fmt", asset_scene.FORMATS)
def test_the_imported_asset_renders_as_cycles_renders_it(fresh, asset_files, fmt):
    def staged():
        scene = asset_scene.import_asset(asset_files[fmt])
        asset_scene.stage(scene, 32, 24)
        return scene

    reference, var_ref, dof = fresh.cycles_reference(staged(), CYCLES_SAMPLES, BOUNCES)
    image, var_image = fresh.fast_lerp_render(staged(), FAST_LERP_SAMPLES, BOUNCES, seed=4)
    warnings = fresh.session_module().LAST_RENDER.warnings
    assert not warnings, warnings
    assert_same_image(image, var_image, reference, var_ref, dof, label=f"asset from {fmt}")
