"""Measured BRDFs through the add-on: ``fast_lerp fit`` prints the fitted colour, smoothness
and error of a MERL file and refuses a bad one in one line (exit 2); the "Fit to Measured
BRDF" operator sets a Fast Lerp node's Color and Smoothness and leaves the node as it was on
a bad file; the Measured BRDF node exports as the kernel's ``measured`` material (its fitted
Fast Lerp proxy, with a warning naming the problem, without a readable file) and Cycles
renders its fitted proxy as it renders a Fast Lerp node of the same colour and smoothness."""

import re

import bpy
import numpy as np
import pytest
from fastlerp_kernel import merl

from bench.scenes import bpy_scene

LAMBERT = (0.5, 0.4, 0.3)


@pytest.fixture(scope="module")
def lambert_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("merl") / "lambert.binary"
    merl.write(path, merl.tabulate(merl.lambert(LAMBERT)))
    return str(path)


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory, lambert_file):
    folder = tmp_path_factory.mktemp("bad")
    data = open(lambert_file, "rb").read()
    truncated, foreign = folder / "truncated.binary", folder / "foreign.binary"
    truncated.write_bytes(data[: len(data) // 2])
    foreign.write_bytes(np.array([90, 90, 90], "<i4").tobytes() + data[12:])
    return {
        "truncated": (str(truncated), "is truncated"),
        "foreign": (str(foreign), r"has dimensions \(90, 90, 90\)"),
        "missing": (str(folder / "none.binary"), "cannot be read"),
    }


def test_fit_command_prints_colour_smoothness_and_error(extension, lambert_file, capsys):
    status = extension.addon.cli.run(["fit", lambert_file, "--brdf-only"])
    out = capsys.readouterr().out.strip().splitlines()
    assert status == 0
    assert len(out) == 1 and out[0].startswith(f"fast_lerp fit: {lambert_file}: colour (")
    colour = [float(x) for x in out[0].split("colour (")[1].split(")")[0].split(",")]
    np.testing.assert_allclose(colour, LAMBERT, rtol=0.01)
    assert "smoothness 0.0000" in out[0] and "relative error" in out[0]


@pytest.mark.parametrize("case", ["truncated", "foreign", "missing"])
def test_fit_command_refuses_a_bad_file_in_one_line(extension, bad_files, capsys, case):
    path, message = bad_files[case]
    status = extension.addon.cli.run(["fit", path])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1, err
    assert err[0].startswith("fast_lerp fit: argument brdf: MERL file")
    assert re.search(message, err[0]), err[0]


def fast_lerp_material():
    mat = bpy_scene.material("Lerp", "fast_lerp", (0.2, 0.9, 0.9), 0.7)
    return mat, bpy_scene.shader_node(mat)


def test_fit_operator_sets_the_fast_lerp_node(fresh, lambert_file, bad_files):
    fresh.empty_scene()
    _, node = fast_lerp_material()
    with bpy.context.temp_override(node=node):
        result = bpy.ops.fast_lerp.fit_measured(filepath=lambert_file, refine_on_images=False)
    assert result == {"FINISHED"}
    np.testing.assert_allclose(node.inputs["Color"].default_value[:3], LAMBERT, rtol=0.01)
    assert node.inputs["Smoothness"].default_value <= 0.01
    before = (tuple(node.inputs["Color"].default_value), node.inputs["Smoothness"].default_value)
    with bpy.context.temp_override(node=node), pytest.raises(RuntimeError, match="is truncated"):
        bpy.ops.fast_lerp.fit_measured(filepath=bad_files["truncated"][0])
    after = (tuple(node.inputs["Color"].default_value), node.inputs["Smoothness"].default_value)
    assert after == before


def measured_material(path: str = ""):
    mat = bpy.data.materials.new("Measured")
    mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    node = tree.nodes.new("ShaderNodeFastLerpMeasured")
    node.filepath = path
    out = tree.nodes.new("ShaderNodeOutputMaterial")
    tree.links.new(node.outputs["BSDF"], out.inputs["Surface"])
    return mat, node


def exported_material(export, name: str):
    out = export.export_scene(bpy.context.evaluated_depsgraph_get())
    return next(m for m in out.scene.materials if m["name"] == name), out.warnings


def test_the_measured_node_exports_its_table_or_its_proxy(fresh, extension, lambert_file,
                                                          bad_files):  # fmt: skip
    export = extension.addon.export
    fresh.empty_scene()
    fresh.add_camera((0, -6, 0), (0, 0, 0))
    mat, node = measured_material(lambert_file)
    fresh.add_mesh_object("Ball", "uv_sphere", mat)
    material, warnings = exported_material(export, "Measured")
    assert material["type"] == "measured" and material["brdf"].path == lambert_file
    assert not warnings
    again, _ = exported_material(export, "Measured")
    assert again["brdf"] is material["brdf"]  # the viewport's re-export reads the file once
    for path, message in (("", "no MERL file chosen"), bad_files["truncated"]):
        node.filepath = path
        bpy.context.view_layer.update()
        material, warnings = exported_material(export, "Measured")
        assert material["type"] == "lerp" and material["smoothness"] == 0.0
        np.testing.assert_allclose(material["color"], [0.8, 0.8, 0.8], rtol=1e-6)
        assert any("Measured BRDF" in w and re.search(message, w)
                   for w in warnings), warnings  # fmt: skip


def test_fit_proxy_sets_what_cycles_renders(fresh, extension, lambert_file):
    """The Measured BRDF node, fitted (in BRDF space: the image stage is tests/kernel/test_fit.py's), renders in Cycles as a Fast Lerp node of the
    fitted colour and s (the same proxy tree, the same seed: equal to float rounding)."""
    scene = fresh.empty_scene(24, 24)
    fresh.add_camera((0, -5, 1.5), (0, 0, 1.0), lens=50.0)
    fresh.set_world(scene.world, (1.0, 1.0, 1.0), 1.0)
    mat, node = measured_material(lambert_file)
    ball = fresh.add_mesh_object("Ball", "uv_sphere", mat, location=(0, 0, 1))
    with bpy.context.temp_override(node=node):
        assert bpy.ops.fast_lerp.fit_measured(refine_on_images=False) == {"FINISHED"}
    assert 0.0 <= node.fit_residual < 0.05 and node.fit_source == lambert_file
    np.testing.assert_allclose(node.fit_color, LAMBERT, rtol=0.02)
    material, _ = exported_material(extension.addon.export, "Measured")
    assert material["type"] == "measured"  # FAST_LERP renders the table, not the proxy
    table_image, _ = fresh.fast_lerp_render(scene, 64, 4)
    scene.render.engine = "CYCLES"
    fresh.unbiased_cycles(scene, 16, 4, 1)
    measured = fresh.render_to_array(scene)
    lerp = bpy_scene.material("Lerp", "fast_lerp", tuple(node.fit_color), node.fit_smoothness)
    ball.data.materials[0] = lerp
    reference = fresh.render_to_array(scene)
    assert reference[..., :3].mean() > 0.1
    np.testing.assert_allclose(measured, reference, atol=1e-4)
    # FAST_LERP: the Lambert table and its fit (s = 0) render the same image (means within 2%)
    fit_image, _ = fresh.fast_lerp_render(scene, 64, 4)
    np.testing.assert_allclose(table_image.mean(axis=(0, 1)), fit_image.mean(axis=(0, 1)),
                               rtol=0.02)  # fmt: skip
