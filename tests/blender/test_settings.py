"""Render Properties of FAST_LERP as Cycles': factory defaults, the Quality presets, and the
settings reaching the kernel."""

import bpy
import pytest


def test_light_path_defaults_are_cycles_factory_defaults(fresh):
    scene = fresh.empty_scene()
    ours, theirs = scene.fast_lerp, scene.cycles
    for name in ("max_bounces", "diffuse_bounces", "glossy_bounces", "sample_clamp_direct",
                 "sample_clamp_indirect", "use_adaptive_sampling", "adaptive_threshold",
                 "adaptive_min_samples", "time_limit", "use_denoising",
                 "preview_adaptive_threshold", "preview_adaptive_min_samples",
                 "use_preview_adaptive_sampling"):  # fmt: skip
        assert getattr(ours, name) == pytest.approx(getattr(theirs, name)), name


def test_a_quality_preset_sets_its_values_and_an_edit_makes_it_custom(fresh, extension):
    presets = extension.addon.properties.PRESETS
    props = fresh.empty_scene().fast_lerp
    props.quality = "PREVIEW"
    for name, value in presets["PREVIEW"].items():
        assert getattr(props, name) == pytest.approx(value), name
    assert props.quality == "PREVIEW"
    props.samples = 77
    assert props.quality == "CUSTOM"


def test_settings_reach_the_kernel(fresh, extension):
    export = extension.addon.export
    scene = fresh.sphere_scene("area", 8, 8)
    props = scene.fast_lerp
    props.use_adaptive_sampling, props.adaptive_threshold, props.samples = True, 0.0, 200
    props.diffuse_bounces, props.sample_clamp_direct, props.time_limit = 2, 1.5, 3.0
    assert props.light_sampler == "TREE"
    props.light_sampler = "POWER"
    settings = export.export_scene(bpy.context.evaluated_depsgraph_get()).settings
    final = settings.final.kernel_options()
    assert final["adaptive_threshold"] == 1.0 / 200  # Cycles' automatic threshold
    assert final["time_limit"] == 3.0 and final["samples"] == 200
    options = settings.kernel_options()
    assert options["diffuse_bounces"] == 2 and options["clamp_direct"] == 1.5
    assert options["light_sampler"] == "power"
