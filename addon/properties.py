"""Render settings of Fast Lerp: scene.fast_lerp and view_layer.fast_lerp.

Names, defaults and meanings are Cycles' (scene.cycles) wherever the setting
exists there, so a Cycles user finds what they know; the Quality presets set
several of them at once.
"""

import math

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty
from fastlerp_kernel import MAX_SAMPLES

MODE_ITEMS = (
    ("NEE", "Next Event", "Path tracing with next-event estimation of the lights (MIS)"),
    (
        "PAPER",
        "Paper",
        "BSDF sampling only: light counts where a path hits an emitter, as the paper",
    ),
)
SAMPLER_ITEMS = (
    ("SOBOL", "Sobol", "Owen-scrambled Sobol (Burley 2020): less noise at equal samples"),
    ("RANDOM", "Random", "Independent random numbers per sample"),
)
LIGHT_SAMPLER_ITEMS = (
    (
        "TREE",
        "Light Tree",
        "Pick lights by their importance at the shaded point (Cycles' light tree)",
    ),
    ("POWER", "Power", "Pick lights in proportion to their power"),
)
GLOSSY_SAMPLER_ITEMS = (
    ("GGX", "GGX", "Glossy BSDF and Principled specular lobes as GGX, as Cycles renders them"),
    (
        "FAST_LERP",
        "Fast Lerp",
        "Glossy BSDF and Principled specular lobes as the Fast Lerp lobe at the smoothness "
        "calibrated to their roughness: faster, less exact",
    ),
)
DENOISING_PASS_ITEMS = (
    ("RGB", "None", "Denoise the image alone"),
    ("RGB_ALBEDO", "Albedo", "Denoise with the albedo of the first surface"),
    ("RGB_ALBEDO_NORMAL", "Albedo and Normal", "Denoise with the albedo and the normal"),
)
PREFILTER_ITEMS = (
    ("NONE", "None", "Use the albedo and normal passes as they are (they are noise free)"),
    ("FAST", "Fast", "Denoise the guiding passes with the image"),
    ("ACCURATE", "Accurate", "Denoise the guiding passes first (best quality, slower)"),
)

# The Quality presets: what each sets (measured in README, bench/presets.py).
PRESETS = {
    "PREVIEW": {
        "samples": 64,
        "use_adaptive_sampling": True,
        "adaptive_threshold": 0.1,
        "max_bounces": 4,
        "diffuse_bounces": 2,
        "glossy_bounces": 2,
        "use_denoising": True,
    },
    "BALANCED": {
        "samples": 256,
        "use_adaptive_sampling": True,
        "adaptive_threshold": 0.03,
        "max_bounces": 8,
        "diffuse_bounces": 4,
        "glossy_bounces": 4,
        "use_denoising": True,
    },
    "FINAL": {
        "samples": 1024,
        "use_adaptive_sampling": True,
        "adaptive_threshold": 0.01,
        "max_bounces": 12,
        "diffuse_bounces": 4,
        "glossy_bounces": 4,
        "use_denoising": True,
    },
}
QUALITY_ITEMS = (
    ("PREVIEW", "Preview", "Fast look development: few samples, coarse noise threshold"),
    ("BALANCED", "Balanced", "Most stills: moderate samples and threshold, denoised"),
    ("FINAL", "Final", "Cycles' defaults of noise threshold and bounces, many samples"),
    ("CUSTOM", "Custom", "Settings changed by hand"),
)

# What a reference render sets: the estimator Cycles' unbiased reference renders
# (compare/cycles.py), every bounce limit equal to Max Bounces.
UNBIASED = {
    "use_adaptive_sampling": False,
    "use_denoising": False,
    "sample_clamp_direct": 0.0,
    "sample_clamp_indirect": 0.0,
    "time_limit": 0.0,
}


def set_unbiased(props) -> None:
    """Make scene.fast_lerp render the unbiased estimator (no adaptive sampling, denoising,
    clamping or time limit; every bounce limit Max Bounces)."""
    for name, value in UNBIASED.items():
        setattr(props, name, value)
    props.diffuse_bounces = props.glossy_bounces = props.max_bounces


_device_items_cache: list[tuple[str, str, str]] = []


def kernel_devices() -> list[tuple[str, str, str]]:
    """The render devices: the CPU, then the Vulkan devices once the kernel renders with Vulkan."""
    if _device_items_cache:
        return list(_device_items_cache)
    items = [("CPU", "CPU", "Render on all CPU cores (or the Threads setting)")]
    try:
        import importlib

        import fastlerp_kernel

        backends = getattr(importlib.import_module("fastlerp_kernel.render"), "BACKENDS", ())
        list_devices = getattr(fastlerp_kernel, "vulkan_devices", None)
        if "vulkan" in backends and list_devices is not None:
            for device in list_devices():
                name = str(device.get("name", f"device {device['index']}"))
                if device.get("is_software"):
                    name += " (software)"
                items.append((f"VULKAN:{device['index']}", name, f"Render with Vulkan on {name}"))
    except Exception:  # a missing or failing backend leaves the CPU
        pass
    return items


def _device_items(_self, _context):
    if not _device_items_cache:
        _device_items_cache[:] = kernel_devices()
    return _device_items_cache


_applying_preset = []


def _apply_quality(self, _context):
    values = PRESETS.get(self.quality)
    if values is None:
        return
    _applying_preset.append(True)
    try:
        for name, value in values.items():
            setattr(self, name, value)
    finally:
        _applying_preset.pop()


def _mark_custom(self, _context):
    if not _applying_preset and self.quality != "CUSTOM":
        values = PRESETS.get(self.quality, {})
        if any(not math.isclose(getattr(self, name), value, rel_tol=1e-6)
               for name, value in values.items()):  # fmt: skip
            self["quality"] = len(QUALITY_ITEMS) - 1  # CUSTOM, without re-applying


def _int(name, description, default, lo=0, hi=1 << 24, preset=False):
    return IntProperty(name=name, description=description, default=default, min=lo, max=hi,
                       update=_mark_custom if preset else None)  # fmt: skip


def _float(name, description, default, lo=0.0, hi=1e6, precision=3, unit="NONE", preset=False):
    return FloatProperty(name=name, description=description, default=default, min=lo, max=hi,
                         soft_max=min(hi, 1e3), precision=precision, unit=unit,
                         update=_mark_custom if preset else None)  # fmt: skip


def _bool(name, description, default, preset=False):
    return BoolProperty(name=name, description=description, default=default,
                        update=_mark_custom if preset else None)  # fmt: skip


_THRESHOLD = "Noise level step to stop sampling at, lower values reduce noise at the cost of time"
_THRESHOLD += " (0: automatic, 1 / Max Samples), as Cycles'"
_MIN_SAMPLES = "Samples before adaptive sampling may stop a pixel (0: automatic, as Cycles')"
_LIMIT = "Bounces of this kind after which a path only gathers emission, as Cycles'"


class FastLerpRenderSettings(bpy.types.PropertyGroup):
    quality: EnumProperty(
        name="Quality",
        description="Presets of samples, noise threshold, bounces and denoising",
        items=QUALITY_ITEMS,
        default="FINAL",  # the defaults below are the Final preset
        update=_apply_quality,
    )
    # Sampling, viewport
    use_preview_adaptive_sampling: _bool(
        "Noise Threshold", "Stop sampling pixels of the viewport once their noise is low", True
    )
    preview_adaptive_threshold: _float("Noise Threshold", _THRESHOLD, 0.1, hi=1.0, precision=4)
    preview_samples: _int(
        "Max Samples", "Samples per pixel of viewport rendering", 1024, 1, MAX_SAMPLES
    )
    preview_adaptive_min_samples: _int("Min Samples", _MIN_SAMPLES, 0, hi=4096)
    use_preview_denoising: _bool("Denoise", "Denoise the viewport's image", True)
    # Sampling, render
    use_adaptive_sampling: _bool(
        "Noise Threshold", "Stop sampling pixels once their noise is low", True, preset=True
    )
    adaptive_threshold: _float(
        "Noise Threshold", _THRESHOLD, 0.01, hi=1.0, precision=4, preset=True
    )
    samples: _int(
        "Max Samples", "Samples per pixel of the final render", 1024, 1, MAX_SAMPLES, preset=True
    )
    adaptive_min_samples: _int("Min Samples", _MIN_SAMPLES, 0, hi=4096)
    time_limit: _float(
        "Time Limit", "Render time limit; the render ends with the pass that reaches it (0: none)",
        0.0, precision=1, unit="TIME_ABSOLUTE",
    )  # fmt: skip
    use_denoising: _bool(
        "Denoise", "Denoise the render with Open Image Denoise (Blender's compositor)", True,
        preset=True,
    )  # fmt: skip
    denoising_input_passes: EnumProperty(
        name="Passes",
        description="Passes that guide the denoiser",
        items=DENOISING_PASS_ITEMS,
        default="RGB_ALBEDO_NORMAL",
    )
    denoising_prefilter: EnumProperty(
        name="Prefilter",
        description="How the denoiser treats the guiding passes",
        items=PREFILTER_ITEMS,
        default="ACCURATE",
    )
    seed: _int("Seed", "Seed of the random numbers: the same seed gives the same image", 0)
    sampler: EnumProperty(
        name="Pattern",
        description="The random numbers of the samples",
        items=SAMPLER_ITEMS,
        default="SOBOL",
    )
    light_sampler: EnumProperty(
        name="Light Sampling",
        description="How next-event estimation picks the light it samples",
        items=LIGHT_SAMPLER_ITEMS,
        default="TREE",
    )
    glossy_sampler: EnumProperty(
        name="Glossy Sampler",
        description="How Glossy BSDF and Principled BSDF specular lobes are sampled",
        items=GLOSSY_SAMPLER_ITEMS,
        default="GGX",
    )
    # Light paths
    mode: EnumProperty(
        name="Light Transport",
        description="How paths gather light",
        items=MODE_ITEMS,
        default="NEE",
    )
    max_bounces: _int("Total", "Total maximum number of bounces (0: direct light only)", 12,
                      hi=999, preset=True)  # fmt: skip
    diffuse_bounces: _int("Diffuse", _LIMIT, 4, hi=999, preset=True)
    glossy_bounces: _int("Glossy", _LIMIT, 4, hi=999, preset=True)
    sample_clamp_direct: _float(
        "Direct Light", "Clamp of a light contribution to the first surface (0: off)", 0.0
    )
    sample_clamp_indirect: _float(
        "Indirect Light", "Clamp of a light contribution after a bounce (0: off)", 10.0
    )
    # Performance
    device: EnumProperty(
        name="Device",
        description="Where the kernel renders",
        items=_device_items,
    )
    threads: _int("Threads", "CPU threads (0: all cores)", 0, hi=1024)


class FastLerpViewLayerSettings(bpy.types.PropertyGroup):
    denoising_store_passes: _bool(
        "Denoising Data",
        "Store the Denoising Normal and Denoising Albedo passes for the compositor",
        False,
    )
    pass_debug_sample_count: _bool(
        "Sample Count", "Samples each pixel took, over Max Samples (adaptive sampling)", False
    )


classes = (FastLerpRenderSettings, FastLerpViewLayerSettings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.fast_lerp = PointerProperty(type=FastLerpRenderSettings)
    bpy.types.ViewLayer.fast_lerp = PointerProperty(type=FastLerpViewLayerSettings)


def unregister():
    del bpy.types.ViewLayer.fast_lerp
    del bpy.types.Scene.fast_lerp
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
