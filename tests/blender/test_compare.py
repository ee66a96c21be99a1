"""Compare with Cycles: the command and its report, the operator, the exact proxy at s = 0 and
s = 1, the calibrated table on a scene the fit never saw, and the extremes of s."""

import importlib
import json
import math
import os
import subprocess

import bpy
import numpy as np
import pytest
import stats
from conftest import ROOT

from bench.scenes import bpy_scene, standard_scene


def module(extension, name):
    """A module of the installed extension (the code the user runs)."""
    return importlib.import_module(f"{extension.__name__}.addon.{name}")


def run_compare(extension, scene, out_dir, **options):
    run = module(extension, "compare.run")
    steps = run.compare(scene, str(out_dir), run.CompareOptions(**options))
    fractions = []
    while True:
        try:
            fractions.append(next(steps)[0])
        except StopIteration as done:
            assert fractions == sorted(fractions) and fractions[-1] == 1.0
            return done.value


def two_material_scene(width=20, height=16):
    scene = bpy_scene.empty_scene(width, height)
    bpy_scene.add_sphere("Ball", bpy_scene.material("satin", "fast_lerp", (0.8, 0.5, 0.3), 0.6),
                         (0.0, 0.0, 1.0), 1.0, 32)  # fmt: skip
    bpy_scene.add_plane("Floor", bpy_scene.material("floor", "fast_lerp", (0.6, 0.6, 0.6), 0.0), 10)
    bpy_scene.add_area_light("Key", (2.0, -2.0, 4.0), (0.0, 0.0, 1.0), 300.0, 1.5)
    bpy_scene.set_world((0.6, 0.7, 0.9), 0.5)
    bpy_scene.camera_on_sphere(6.0, 20.0, (0.0, 0.0, 0.8), 40.0)
    scene.fast_lerp.max_bounces = 2
    return scene


def fast_lerp_cli(*args, timeout=240):
    return subprocess.run([os.path.join(ROOT, "fast-lerp"), *args], capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ))  # fmt: skip


def log_log_time(seconds, noise, target):
    """Independent of the add-on: the time at ``target`` noise between bracketing points of the
    trade curve in order of time (at a few milliseconds a render, a larger count may finish
    sooner than a smaller one)."""
    seconds, noise = zip(*sorted(zip(seconds, noise, strict=True)), strict=True)
    for i in range(len(seconds) - 1):
        lo, hi = sorted((noise[i], noise[i + 1]))
        if lo <= target <= hi and noise[i] != noise[i + 1]:
            f = (math.log(target) - math.log(noise[i])) / (
                math.log(noise[i + 1]) - math.log(noise[i])
            )
            return math.exp(
                math.log(seconds[i]) + f * (math.log(seconds[i + 1]) - math.log(seconds[i]))
            )
    return None


def test_compare_command_writes_a_report_its_images_reproduce(fresh, tmp_path):
    from fastlerp_kernel.image_io import read_image

    two_material_scene()
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    out = tmp_path / "report"
    run = fast_lerp_cli("compare", str(blend), "--out", str(out), "--samples", "4,8,16",
                        "--reference-samples", "128", "--cycles-seeds", "2",
                        "--series-seeds", "2")  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    assert "[100.0%]" in run.stdout and "relative error" in run.stdout
    report = json.loads((out / "report.json").read_text())
    assert report["resolution"] == [20, 16] and report["samples"] == [4, 8, 16]
    assert report["series_seeds"] == 2
    materials = {m["name"]: m for m in report["materials"]}
    assert set(materials) == {"satin", "floor"}
    assert materials["satin"]["s"] == pytest.approx(0.6) and materials["floor"]["s"] == 0.0

    def image(name):
        return read_image(out / name)[..., :3].astype(np.float64)

    files = report["files"]
    fast_lerp, cycles = (
        image(files["references"]["fast_lerp"]),
        image(files["references"]["cycles"]),
    )
    assert fast_lerp.shape == (16, 20, 3)
    denoised = report["denoised"]
    assert denoised["error"] is None and denoised["samples"] == 16
    for key in ("raw", "denoised"):
        assert denoised[f"relative_error_{key}"] == pytest.approx(
            stats.relative_error(image(files[f"{key}_exr"]), cycles), rel=1e-6
        )
    assert not np.array_equal(image(files["raw_exr"]), image(files["denoised_exr"]))
    regions = [(report["image"], None)] + [(m, read_image(out / m["mask"])[..., 0]) for m in
                                           report["materials"]]  # fmt: skip
    for region, weight in regions:
        for key in ("relative_error", "equal_spp_speedup", "equal_noise_speedup", "noise_floor"):
            assert isinstance(region[key], float), key
        assert region["relative_error"] == pytest.approx(
            stats.relative_error(fast_lerp, cycles, weight), rel=1e-6
        )
        for engine in ("fast_lerp", "cycles", "kernel_ggx"):
            series = region["engines"][engine]
            assert series["samples"] == [4, 8, 16] and all(t > 0 for t in series["seconds"])
            ref = image(files["references"][engine])
            var = image(files["variances"][engine])
            assert series["seeds"] == [2, 2, 2]
            for n, noise in zip(series["samples"], series["relative_rmse"], strict=True):
                names = files["series_seeds"][engine][str(n)]
                assert len(names) == 2 and names[0] == files["series"][engine][str(n)]
                seeds = [image(name) for name in names]
                assert not np.array_equal(seeds[0], seeds[1])
                assert noise == pytest.approx(
                    stats.relative_rmse(seeds, ref, weight, var), rel=1e-6, abs=1e-9
                )
        fl, cy = region["engines"]["fast_lerp"], region["engines"]["cycles"]
        assert region["equal_spp_speedup"] == pytest.approx(cy["seconds"][-1] / fl["seconds"][-1])
        assert region["equal_noise_level"] == pytest.approx(fl["relative_rmse"][-1])
        expected = log_log_time(cy["seconds"], cy["relative_rmse"], fl["relative_rmse"][-1])
        if not region["equal_noise_extrapolated"]:
            assert region["equal_noise_speedup"] == pytest.approx(expected / fl["seconds"][-1])
        ggx = region["engines"]["kernel_ggx"]
        assert region["kernel_ggx"]["equal_spp_speedup"] == pytest.approx(
            ggx["seconds"][-1] / fl["seconds"][-1]
        )
    html = (out / "report.html").read_text()
    for name in ("fast_lerp.png", "cycles.png", "difference.png", "difference_scale.png",
                 "trade_curves_0.png", "trade_curves_2.png"):  # fmt: skip
        assert name in html and (out / name).stat().st_size > 0, name


def test_compare_rejects_bad_input(fresh, tmp_path):
    run = fast_lerp_cli("compare", str(tmp_path / "missing.blend"), "--out", str(tmp_path))
    assert run.returncode == 1 and "no such .blend file" in run.stderr
    run = fast_lerp_cli("compare", "x.blend", "--out", str(tmp_path), "--samples", "16")
    assert run.returncode == 2 and "at least two sample counts" in run.stderr
    run = fast_lerp_cli("compare", "x.blend", "--out", str(tmp_path), "--samples", "8,a")
    assert run.returncode == 2 and "'a' is not a whole number" in run.stderr
    bpy_scene.empty_scene(8, 8)
    blend = tmp_path / "no_camera.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    run = fast_lerp_cli("compare", str(blend), "--out", str(tmp_path / "out"))
    assert run.returncode == 1 and "no active camera" in run.stderr


def test_operator_in_the_render_menu_restores_the_scene(fresh, tmp_path):
    scene = two_material_scene(12, 10)
    scene.render.engine = "BLENDER_EEVEE"
    scene.cycles.samples, scene.cycles.use_adaptive_sampling = 77, True
    names = [f.__name__ for f in getattr(bpy.types.TOPBAR_MT_render.draw, "_draw_funcs", [])]
    assert "draw_render_menu" in names
    result = bpy.ops.fast_lerp.compare_with_cycles(
        directory=str(tmp_path / "op"), samples="2,4", reference_samples=32, cycles_seeds=2,
        kernel_ggx=False,
    )  # fmt: skip
    assert result == {"FINISHED"}
    report = json.loads((tmp_path / "op" / "report.json").read_text())
    assert "kernel_ggx" not in report["image"]["engines"]
    assert scene.render.engine == "BLENDER_EEVEE"
    assert scene.cycles.samples == 77 and scene.cycles.use_adaptive_sampling
    with pytest.raises(RuntimeError, match="at least two sample counts"):
        bpy.ops.fast_lerp.compare_with_cycles(directory=str(tmp_path / "op"), samples="4")


def test_relative_error_under_one_percent_where_the_proxy_is_exact(fresh, extension, tmp_path):
    """Materials at s = 0 and s = 1 only: Cycles' proxy is the same BSDF, so the converged images
    agree to within their noise (about 0.5% here)."""
    scene = bpy_scene.empty_scene(16, 16)
    bpy_scene.add_sphere("Mirror", bpy_scene.material("mirror", "fast_lerp", (0.9,) * 3, 1.0),
                         (0.6, 0.0, 1.0), 1.0, 48)  # fmt: skip
    bpy_scene.add_sphere("Ball", bpy_scene.material("chalk", "fast_lerp", (0.8, 0.5, 0.3), 0.0),
                         (-1.2, 0.8, 0.6), 0.6, 48)  # fmt: skip
    bpy_scene.add_plane("Floor", bpy_scene.material("floor", "fast_lerp", (0.6,) * 3, 0.0), 12.0)
    bpy_scene.add_area_light("Key", (2.0, -2.0, 4.0), (0.0, 0.0, 1.0), 300.0, 3.0)
    bpy_scene.set_world((0.8, 0.85, 0.9), 1.0)
    bpy_scene.camera_on_sphere(6.0, 25.0, (0.0, 0.0, 0.7), 40.0)
    scene.fast_lerp.max_bounces = 2
    report = run_compare(extension, scene, tmp_path, samples=(8, 16), reference_samples=16384,
                         cycles_seeds=4, kernel_ggx=False, save_images=False)  # fmt: skip
    assert {m["name"] for m in report["materials"]} == {"mirror", "chalk", "floor"}
    for region in [report["image"], *report["materials"]]:
        assert region["relative_error"] < 0.01, region.get("name", "whole image")


def test_calibrated_table_beats_the_simple_mapping_on_an_unseen_scene(fresh, extension):
    """A torus under a sun and a point light (the fit saw spheres under area lights and a world):
    Cycles with the node's calibrated proxy is nearer FAST_LERP than with the first mapping."""
    calibration = module(extension, "calibration")
    cycles = module(extension, "compare.cycles")
    kernel = module(extension, "compare.kernel")
    smoothness = (0.45, 0.8)
    scene = bpy_scene.empty_scene(24, 24)
    lerp = [bpy_scene.material(f"s{s}", "fast_lerp", (0.7, 0.7, 0.75), s) for s in smoothness]
    for i, mat in enumerate(lerp):
        bpy.ops.mesh.primitive_torus_add(location=(1.3 * (2 * i - 1), 0.0, 0.5),
                                         rotation=(1.0, 0.3 * i, 0.0), major_radius=0.9,
                                         minor_radius=0.35, major_segments=48, minor_segments=24)  # fmt: skip
        bpy.ops.object.shade_smooth()
        bpy.context.active_object.data.materials.append(mat)
    bpy_scene.add_plane("Floor", bpy_scene.material("floor", "diffuse", (0.3, 0.3, 0.3)), 20.0)
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy, sun.data.angle = 4.0, math.radians(6.0)
    sun.rotation_euler = (math.radians(50), math.radians(-30), 0.0)
    scene.collection.objects.link(sun)
    point = bpy.data.objects.new("Point", bpy.data.lights.new("Point", "POINT"))
    point.data.energy, point.data.shadow_soft_size = 400.0, 0.3
    point.location = (-2.0, -3.0, 3.0)
    scene.collection.objects.link(point)
    bpy_scene.set_world((0.5, 0.6, 0.8), 0.3)
    bpy_scene.camera_on_sphere(7.0, 35.0, (0.0, 0.0, 0.4), 40.0)
    exported = kernel.exported_scene(bpy.context.evaluated_depsgraph_get())
    names = [m["name"] for m in exported.scene.materials]
    coverage = kernel.coverage(exported.scene)
    weight = sum(coverage[..., names.index(mat.name)] for mat in lerp)
    fast_lerp, _, _ = kernel.render(exported.scene, 2048, 3, 3, "nee")

    def cycles_image():
        with cycles.unbiased_settings(scene, 3):
            image, _ = cycles.render(scene, 1024, 5)
        return image[..., :3]

    calibrated = cycles_image()
    for mat, s in zip(lerp, smoothness, strict=True):
        nodes, links = mat.node_tree.nodes, mat.node_tree.links
        diffuse = nodes.new("ShaderNodeBsdfDiffuse")
        glossy = nodes.new("ShaderNodeBsdfAnisotropic")
        glossy.distribution = "MULTI_GGX"
        glossy.inputs["Roughness"].default_value = calibration.simple_roughness(s)
        for node in (diffuse, glossy):
            node.inputs["Color"].default_value = (0.7, 0.7, 0.75, 1.0)
        mix = nodes.new("ShaderNodeMixShader")
        mix.inputs["Fac"].default_value = 1.0 - calibration.simple_diffuse_mix(s)
        links.new(diffuse.outputs[0], mix.inputs[1])
        links.new(glossy.outputs[0], mix.inputs[2])
        links.new(mix.outputs[0], nodes["Material Output"].inputs["Surface"])
    simple = cycles_image()
    error_calibrated = stats.relative_error(fast_lerp, calibrated, weight)
    error_simple = stats.relative_error(fast_lerp, simple, weight)
    assert error_calibrated < error_simple, (error_calibrated, error_simple)


@pytest.mark.parametrize("s", [0.0, 1e-6, 0.5, 1.0 - 1e-6, 1.0])
def test_extremes_of_s_at_a_grazing_camera(fresh, extension, s):
    """No NaN or infinity, and no black or white pixel where Cycles has none."""
    kernel = module(extension, "compare.kernel")
    cycles = module(extension, "compare.cycles")
    scene = standard_scene.build("plastic", smoothness=s, size=20, grazing=True)
    exported = kernel.exported_scene(bpy.context.evaluated_depsgraph_get())
    image, _, _ = kernel.render(exported.scene, 128, 1, 4, "nee")
    with cycles.unbiased_settings(scene, 4):
        reference, _ = cycles.render(scene, 128, 1)
    reference = reference[..., :3]
    assert np.all(np.isfinite(image))
    luminance, cycles_luminance = image.mean(axis=2), reference.mean(axis=2)
    black = (luminance <= 0.0) & (cycles_luminance > 1e-3)
    assert not black.any(), f"{int(black.sum())} black pixels Cycles does not have"
    white = luminance > 4.0 * cycles_luminance.max()
    assert not white.any(), f"{int(white.sum())} pixels far brighter than any of Cycles'"


def test_compare_stops_soon_after_a_cancel(fresh, extension, tmp_path):
    run, kernel = module(extension, "compare.run"), module(extension, "compare.kernel")
    scene = two_material_scene(12, 10)
    scene.cycles.samples = 77
    calls = []
    steps = run.compare(scene, str(tmp_path), run.CompareOptions(samples=(2, 4),
                        reference_samples=4096), should_cancel=lambda: len(calls) > 2)  # fmt: skip
    with pytest.raises(kernel.Cancelled):
        for _ in steps:
            calls.append(1)
    assert len(calls) == 3 and scene.cycles.samples == 77
    assert not (tmp_path / "report.json").exists()


def test_trade_curve_interpolation(extension):
    metrics = module(extension, "compare.metrics")
    seconds = [1.0, 2.0, 4.0, 8.0]
    noise = [t**-0.5 for t in seconds]
    t, extrapolated = metrics.time_at_noise(seconds, noise, 3.0**-0.5)
    assert t == pytest.approx(3.0) and not extrapolated
    t, extrapolated = metrics.time_at_noise(seconds, noise, 32.0**-0.5)
    assert t == pytest.approx(32.0) and extrapolated
    # A curve that does not fall: Monte Carlo's time^(-1/2) through the least noisy point.
    t, extrapolated = metrics.time_at_noise([1.0, 2.0], [0.1, 0.2], 0.05)
    assert t == pytest.approx(4.0) and extrapolated
    speedup, level, _ = metrics.equal_noise_speedup([0.5, 1.0], [0.2, 0.1], seconds, noise)
    assert level == 0.1 and speedup == pytest.approx(100.0)
    with pytest.raises(ValueError, match="differ in shape"):
        metrics.relative_error(np.zeros((2, 2, 3)), np.zeros((2, 3, 3)))
