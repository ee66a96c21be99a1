"""EEVEE beside Cycles: the Fast Lerp node's proxy rasterised, images read back as numpy arrays.

EEVEE evaluates the node's proxy tree as Cycles does, but as a rasteriser: lights
through shadow maps, indirect light from screen-space ray tracing and its horizon
scan (without them a scene's bounce light is missing), the world through its
light probe. ``reference_settings`` switches a scene to EEVEE with ray tracing on
and no clamping for a ``with`` block and restores it after. Headless, EEVEE draws
with whatever OpenGL the machine has (on a machine without a GPU, Mesa's llvmpipe
through EGL); its "EGL_BAD_MATCH" lines at start-up are harmless.
"""

from __future__ import annotations

import contextlib
import time

import bpy
import numpy as np

from . import cycles

FIXED = {
    "use_raytracing": True,
    "ray_tracing_method": "SCREEN",
    "clamp_surface_direct": 0.0,
    "clamp_surface_indirect": 0.0,
}
RAY_TRACING_FIXED = {"resolution_scale": "1"}


@contextlib.contextmanager
def reference_settings(scene):
    """EEVEE with ray tracing at full resolution and no clamping; restored on exit."""
    eevee = scene.eevee
    options = eevee.ray_tracing_options
    saved_engine = scene.render.engine
    saved = cycles.save_settings(eevee, (*FIXED, "taa_render_samples"))
    saved_options = cycles.save_settings(options, RAY_TRACING_FIXED)
    saved_render = cycles.save_settings(scene.render, cycles.RENDER_FIXED)
    saved_image = cycles.save_settings(scene.render.image_settings, cycles.IMAGE_SETTINGS)
    try:
        scene.render.engine = "BLENDER_EEVEE"
        for owner, fixed in ((eevee, FIXED), (options, RAY_TRACING_FIXED),
                             (scene.render, cycles.RENDER_FIXED)):  # fmt: skip
            for name, value in fixed.items():
                setattr(owner, name, value)
        yield
    finally:
        scene.render.engine = saved_engine
        cycles.restore_settings(eevee, saved)
        cycles.restore_settings(options, saved_options)
        cycles.restore_settings(scene.render, saved_render)
        cycles.restore_settings(scene.render.image_settings, saved_image)


def render(scene, samples: int) -> tuple[np.ndarray, float]:
    """Render with EEVEE at ``samples`` (inside ``reference_settings``): (image, seconds).

    EEVEE's samples are its anti-aliasing and soft-shadow jitter, not a Monte Carlo
    estimate: a render repeats exactly. The seconds include its shader compilation.
    """
    scene.eevee.taa_render_samples = samples
    start = time.perf_counter()
    bpy.ops.render.render()
    seconds = time.perf_counter() - start
    return cycles.render_result_array(scene), seconds
