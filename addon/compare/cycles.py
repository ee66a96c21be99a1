"""Cycles as a reference: its biasing defaults undone, images read back as numpy arrays.

A converged Cycles image is only a reference once Cycles renders the same
estimator as the kernel: no adaptive sampling or denoising, no clamping, no light
threshold, no glossy blur, caustics on, every bounce limit equal to Max Bounces,
and a box pixel filter of one pixel (the kernel's filter). ``unbiased_settings``
applies that for the duration of a ``with`` block and restores the scene after.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import time

import bpy
import numpy as np

BOUNCE_LIMITS = (
    "max_bounces",
    "diffuse_bounces",
    "glossy_bounces",
    "transmission_bounces",
    "volume_bounces",
    "transparent_max_bounces",
)
FIXED = {
    "device": "CPU",
    "use_adaptive_sampling": False,
    "use_denoising": False,
    "use_preview_denoising": False,
    "sample_clamp_direct": 0.0,
    "sample_clamp_indirect": 0.0,
    "light_sampling_threshold": 0.0,
    "blur_glossy": 0.0,
    "caustics_reflective": True,
    "caustics_refractive": True,
    "pixel_filter_type": "BOX",
    "filter_width": 1.0,
    "use_animated_seed": False,
    "use_guiding": False,
    "use_layer_samples": "IGNORE",
    "time_limit": 0.0,
}
RENDER_FIXED = {
    "use_compositing": False,
    "use_sequencer": False,
    "threads_mode": "AUTO",
    "film_transparent": False,
}

# What render_result_array sets to write its EXR.
IMAGE_SETTINGS = ("file_format", "color_depth", "color_mode")


def save_settings(owner, names) -> dict:
    """The current values of ``owner``'s properties ``names`` (those it has)."""
    return {name: getattr(owner, name) for name in names if hasattr(owner, name)}


def restore_settings(owner, saved: dict) -> None:
    """Set back what ``save_settings`` returned, skipping what can no longer be set."""
    for name, value in saved.items():
        with contextlib.suppress(AttributeError, TypeError):
            setattr(owner, name, value)


@contextlib.contextmanager
def unbiased_settings(scene, bounces: int):
    """Cycles settings for a reference render of ``scene``; restored on exit."""
    cycles = scene.cycles
    layers = list(scene.view_layers)
    saved_engine = scene.render.engine
    saved_cycles = save_settings(cycles, (*FIXED, *BOUNCE_LIMITS, "samples", "seed"))
    saved_render = save_settings(scene.render, (*RENDER_FIXED, "use_crop_to_border"))
    saved_layers = [save_settings(layer.cycles, ("use_denoising",)) for layer in layers]
    saved_image = save_settings(scene.render.image_settings, IMAGE_SETTINGS)
    try:
        scene.render.engine = "CYCLES"
        for name, value in FIXED.items():
            if hasattr(cycles, name):
                setattr(cycles, name, value)
        for name in BOUNCE_LIMITS:
            setattr(cycles, name, bounces)
        for name, value in RENDER_FIXED.items():
            setattr(scene.render, name, value)
        scene.render.use_crop_to_border = True
        for layer in layers:
            layer.cycles.use_denoising = False
        yield
    finally:
        scene.render.engine = saved_engine
        restore_settings(cycles, saved_cycles)
        restore_settings(scene.render, saved_render)
        for layer, saved in zip(layers, saved_layers, strict=True):
            restore_settings(layer.cycles, saved)
        restore_settings(scene.render.image_settings, saved_image)


def render_result_array(scene) -> np.ndarray:
    """The last render's Combined as (H, W, 4) float32 linear RGBA, row 0 at the top."""
    from fastlerp_kernel.image_io import read_image

    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.color_mode = "RGBA"
    with tempfile.TemporaryDirectory(prefix="fast-lerp-cycles-") as tmp:
        path = os.path.join(tmp, "render.exr")
        bpy.data.images["Render Result"].save_render(filepath=path, scene=scene)
        image = read_image(path)
    if image.shape[2] == 3:
        image = np.concatenate([image, np.ones_like(image[..., :1])], axis=2)
    return image[..., :4]


def render(scene, samples: int, seed: int) -> tuple[np.ndarray, float]:
    """Render with Cycles at ``samples`` (inside ``unbiased_settings``): (image, seconds).

    The seconds are the wall time of the whole render (sync, BVH, path tracing).
    """
    scene.cycles.samples = samples
    scene.cycles.seed = seed
    start = time.perf_counter()
    bpy.ops.render.render()
    seconds = time.perf_counter() - start
    return render_result_array(scene), seconds
