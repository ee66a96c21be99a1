"""Rendering a Scene with the kernel: the public entry points, their limits and results.

``render(scene, ...)`` checks the scene and the arguments, packs the scene
(packing.py: Cycles' light units into the kernel's radiances), builds the BVH and renders
progressively on the CPU or on a Vulkan device. ``prepare(scene)`` does the
packing and the BVH once, for repeated renders of the same scene (the
viewport, the benchmarks); a Vulkan device keeps its upload of a prepared
scene until the scene is freed.

Backends: ``'cpu'``; ``'vulkan'`` (the best Vulkan device, a software one
only if there is nothing else); ``'vulkan:N'`` (device N of
``vulkan_devices()``); ``'auto'`` (the best real GPU, else the CPU: never a
software device). Both backends draw the same random numbers for a pixel's
sample, so their images agree up to floating-point differences.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._checks import MAX_SEED, callable_or_none, integer, real
from .materials import pack_materials, pack_measured, pack_textures
from .packing import (
    LIGHT_SAMPLERS,
    MODES,
    SAMPLERS,
    clamp_radiance,
    env_table,
    frame_params,
    pack_lights,
    pack_triangles,
    pack_uvs,
)
from .scene import Scene
from .vulkan import select_backend

BACKENDS = ("cpu", "auto", "vulkan", "vulkan:N")
DEFAULT_TIMEOUT_S = 30.0
PASSES = ("depth", "normal", "albedo")
# From the sampler's layout (sampler.h, exported by _core): the random sampler keys
# (sample, dimension group) in one 32-bit word, 2048 groups a sample.
MAX_SAMPLES = int(_core.MAX_SAMPLES)  # samples per pixel of one frame
MAX_BOUNCES = int(_core.MAX_BOUNCES)
MAX_THREADS = 1024  # the pool starts what the machine allows of these (threads=0: all cores)


@dataclass
class ProgressUpdate:
    """What a progress callback receives (``image`` rows top first)."""

    samples_done: int
    samples_total: int
    elapsed: float
    rays: int
    image: np.ndarray


@dataclass
class RenderResult:
    combined: np.ndarray  # (H, W, 4) float32 linear RGBA, row 0 at the top
    # (H, W, 3) per-sample variance of the radiance: variance / count is the variance of the
    # pixel mean for independent samples (sampler "random"); under "sobol" it is a
    # conservative bound (see render()).
    variance: np.ndarray
    count: np.ndarray  # (H, W) samples taken per pixel
    samples: int  # samples completed by every pixel of the window still sampling
    cancelled: bool
    seconds: float
    rays: int
    build_seconds: float
    depth: np.ndarray | None = None  # (H, W) distance along the camera's -z, inf: background
    normal: np.ndarray | None = None  # (H, W, 3) world-space shading normal of the first hit
    albedo: np.ndarray | None = None  # (H, W, 3) colour of the first hit
    warnings: list[str] = field(default_factory=list)
    backend: str = "cpu"  # what rendered it: "cpu" or "vulkan:N"
    first_sample: int = 0  # the frame's first sample in it (merge.py)
    time_limited: bool = False  # the time limit ended the render
    converged: bool = False  # adaptive sampling stopped every pixel before `samples`

    @property
    def rays_per_second(self) -> float:
        return self.rays / self.seconds if self.seconds > 0 else 0.0


def _mean_and_variance(raw: dict, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each pixel's mean RGBA and sample variance from the kernel's sums (PixelAccum in
    layout.h): about its first sample K where K lies in [0, 2 mean], where the float32
    rounding of those sums, n u E[(L - K)^2], is at most that of the plain sums, n u E[L^2]
    (a bright pixel of little noise: sum_sq - sum^2 / n cancels, and sum / n carries the
    rounding of a sum ~ n L), else from the plain sums. In double: a square of samples up
    to MAX_SAMPLE_RADIANCE passes the float32 range."""
    denom = np.maximum(n - 1, 1)
    mean = (raw["sum"] / n.astype(np.float32)).astype(np.float64)  # as before the shift
    total = raw["sum"][..., :3].astype(np.float64)
    plain = (raw["sum_sq"] - total * (total / n)) / denom
    dev = raw["sum_dev"].astype(np.float64)
    shifted = (raw["sum_sq_dev"] - dev * (dev / n)) / denom
    about_k = np.abs(mean[..., :3] - raw["shift"]) <= np.abs(mean[..., :3])
    mean[..., :3] = np.where(about_k, raw["shift"] + dev / n, mean[..., :3])
    return mean, np.where(about_k, shifted, plain)


@dataclass
class Prepared:
    """A packed scene with its BVH, ready for repeated renders."""

    core: object
    scene: Scene
    lights: np.ndarray
    warnings: list[str]


# ---- the public entry points ---------------------------------------------------


def _scene_arg(scene) -> None:
    if isinstance(scene, Scene):
        return
    hint = " (read a scene file with Scene.load)" if isinstance(scene, (str, bytes)) else ""
    raise ValueError(
        f"scene must be a fastlerp_kernel.Scene or Prepared, got {type(scene).__name__}{hint}"
    )


def prepare(scene: Scene, threads: int = 0) -> Prepared:
    """Check and pack ``scene`` and build its BVH (ValueError names a fault)."""
    _scene_arg(scene)
    threads = integer("threads", threads, 0, MAX_THREADS)
    checked = scene.validate()
    corners, normals, smooth, material = pack_triangles(checked)
    env = env_table(checked)
    lights = pack_lights(checked, env)
    mats, refs = pack_materials(checked.materials)
    images, texels = pack_textures(checked.textures, env[0])
    uvs, has_uvs = pack_uvs(checked)
    warnings = clamp_radiance(checked, lights, mats)
    core = _core.prepare_scene(
        corners,
        normals,
        smooth,
        material,
        mats.view(np.uint8),
        lights.view(np.uint8),
        uvs,
        has_uvs,
        refs.view(np.uint8),
        images.view(np.uint8),
        texels,
        pack_measured(checked.materials),
        threads,
    )
    if core.dropped_degenerate:
        warnings.append(f"skipped {core.dropped_degenerate} zero-area triangle(s)")
    if core.dropped_non_finite:
        warnings.append(f"skipped {core.dropped_non_finite} triangle(s) with a non-finite corner")
    return Prepared(core, checked, lights, warnings)


def _passes(passes) -> tuple[str, ...]:
    """The extra passes asked for: a list or tuple of names from PASSES."""
    if not isinstance(passes, (list, tuple, set, frozenset)):
        raise ValueError(
            f"passes must be a list of pass names ({', '.join(PASSES)}), "
            f"got {type(passes).__name__}"
        )
    for p in passes:
        if not isinstance(p, str) or p not in PASSES:
            raise ValueError(f"passes: unknown pass {p!r} (known: {', '.join(PASSES)})")
    return tuple(passes)


def automatic_min_samples(threshold: float) -> int:
    """Cycles' automatic Min Samples for a noise threshold: 0.1 -> 32, 0.01 -> 64, 0.001 -> 128."""
    return max(4, math.ceil(16.0 / threshold**0.3))


def _light_paths(max_bounces, diffuse_bounces, glossy_bounces, clamp_direct, clamp_indirect):
    """The light-path fields of the frame (packing.frame_params), checked."""
    out = {"max_bounces": integer("max_bounces", max_bounces, 0, MAX_BOUNCES)}
    for name, value in (("diffuse_bounces", diffuse_bounces), ("glossy_bounces", glossy_bounces)):
        value = out["max_bounces"] if value is None else value
        out[f"max_{name}"] = integer(name, value, 0, MAX_BOUNCES)
    out["clamp_direct"] = real("clamp_direct", clamp_direct, 0.0)
    out["clamp_indirect"] = real("clamp_indirect", clamp_indirect, 0.0)
    return out


def render(
    scene: Scene | Prepared,
    *,
    samples: int = 16,
    first_sample: int = 0,
    total_samples: int | None = None,
    max_bounces: int = 8,
    mode: str = "nee",
    seed: int = 0,
    sampler: str = "sobol",
    threads: int = 0,
    backend: str = "cpu",
    passes=(),
    progress=None,
    should_cancel=None,
    update_interval: float = 0.25,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    light_sampler: str = "tree",
    diffuse_bounces: int | None = None,
    glossy_bounces: int | None = None,
    clamp_direct: float = 0.0,
    clamp_indirect: float = 0.0,
    time_limit: float = 0.0,
    adaptive_threshold: float = 0.0,
    adaptive_min_samples: int = 0,
) -> RenderResult:
    """Render progressively; see the module and scene.py for the conventions.

    ``progress(ProgressUpdate)`` runs at most every ``update_interval`` seconds
    and after the last pass; ``should_cancel()`` is polled about every 20 ms
    and a True stops the render within half a second, returning the partial
    image with ``cancelled`` set. ``threads`` applies to the CPU backend;
    ``timeout_s`` to Vulkan: a dispatch (about 25 ms of work) still running
    after it raises VulkanTimeoutError (a device's first dispatch, which may
    include the driver's shader compile, gets at least 600 s). A lost device raises
    VulkanDeviceLostError, a scene or image beyond a device limit
    VulkanLimitError; after any of them the next render works.
    ``light_sampler`` picks NEE's light: ``'tree'`` (the light tree, by importance
    at the shading point) or ``'power'`` (in proportion to power).

    ``first_sample`` and ``total_samples`` split a frame: the render draws the
    frame's samples [first_sample, first_sample + samples) of total_samples
    (default first_sample + samples), each a pure function of (pixel, sample,
    dimension, seed) and of total_samples (the Sobol index space), so ranges of
    one total rendered apart and merged (``merge_results``) make the render of
    all of them at once. Sobol's index shuffle is sized by
    total_samples, so a split frame draws the samples of the whole.

    ``sampler``: "sobol" (default; Owen-scrambled Sobol, Burley 2020, sampler.h) or
    "random" (independent pcg4d numbers). Sample i of a pixel is the same whatever the
    threads, tiles or backend.

    ``variance`` is the unbiased sample variance of a pixel's per-sample radiance; every
    sample of either sampler is uniformly distributed, so it estimates the variance of one
    sample in both. ``variance / count`` is then the variance of the pixel mean for
    independent samples ("random"). Owen-scrambled Sobol samples of one pixel are not
    independent: their mean varies less, so under "sobol" ``variance / count`` is a
    conservative error bar (on the direct-light test scene the spread of the mean over
    independent seeds is 2% of it at 64 spp; tests/kernel/test_sampler.py). A test that
    needs the exact variance of a mean renders independent seeds or uses "random".

    Light paths as Cycles': ``diffuse_bounces`` and ``glossy_bounces`` limit the
    scatters of each kind (None: ``max_bounces``), ``clamp_direct`` and
    ``clamp_indirect`` clamp contributions (0: off). ``time_limit`` (seconds,
    0: none) ends the render with the pass that reaches it. ``adaptive_threshold``
    > 0 is Cycles' Noise Threshold of adaptive sampling (0: off), checked every
    16 samples after ``adaptive_min_samples`` (0: Cycles' automatic count); the
    ``count`` of the result says how many samples each pixel took.
    """
    if not isinstance(scene, Prepared):
        _scene_arg(scene)
    samples = integer("samples", samples, 1, MAX_SAMPLES)
    first_sample = integer("first_sample", first_sample, 0, MAX_SAMPLES - samples)
    if total_samples is None:
        total_samples = first_sample + samples
    total_samples = integer("total_samples", total_samples, first_sample + samples, MAX_SAMPLES)
    light_paths = _light_paths(
        max_bounces, diffuse_bounces, glossy_bounces, clamp_direct, clamp_indirect
    )
    time_limit = real("time_limit", time_limit, 0.0)
    adaptive_threshold = real("adaptive_threshold", adaptive_threshold, 0.0)
    adaptive_min_samples = integer("adaptive_min_samples", adaptive_min_samples, 0, MAX_SAMPLES)
    if adaptive_threshold > 0 and adaptive_min_samples == 0:
        adaptive_min_samples = automatic_min_samples(adaptive_threshold)
    seed = integer("seed", seed, 0, MAX_SEED)
    threads = integer("threads", threads, 0, MAX_THREADS)
    if not isinstance(mode, str) or mode.lower() not in MODES:
        raise ValueError(f"mode must be 'nee' or 'paper', got {mode!r}")
    mode = mode.lower()
    if not isinstance(sampler, str) or sampler.lower() not in SAMPLERS:
        raise ValueError(f"sampler must be 'sobol' or 'random', got {sampler!r}")
    sampler = sampler.lower()
    if not isinstance(light_sampler, str) or light_sampler not in LIGHT_SAMPLERS:
        raise ValueError(f"light_sampler must be 'tree' or 'power', got {light_sampler!r}")
    if not isinstance(backend, str):
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    resolved = select_backend(backend)
    timeout_s = real("timeout_s", timeout_s, 0.0, lo_open=True)
    passes = _passes(passes)
    update_interval = real("update_interval", update_interval, 0.0)
    callable_or_none("progress", progress)
    callable_or_none("should_cancel", should_cancel)

    t0 = time.perf_counter()
    prepared = scene if isinstance(scene, Prepared) else prepare(scene, threads)
    build_seconds = time.perf_counter() - t0
    frame = frame_params(
        prepared.scene,
        light_paths,
        mode,
        seed,
        light_sampler,
        first_sample,
        total_samples,
        sampler,
    )

    def poll(done, rays, seconds, image):
        if image is not None and progress is not None:
            progress(ProgressUpdate(done, samples, seconds, rays, image))
        return bool(should_cancel()) if should_cancel is not None else False

    frame_bytes = np.frombuffer(frame.tobytes(), np.uint8)
    adaptive_and_time = (time_limit, adaptive_threshold, adaptive_min_samples)
    if resolved == "cpu":
        raw = prepared.core.render(
            frame_bytes, samples, threads, bool(passes), float(update_interval),
            *adaptive_and_time, poll,
        )  # fmt: skip
    else:
        raw = prepared.core.render_vulkan(
            int(resolved.split(":")[1]),
            frame_bytes,
            samples,
            bool(passes),
            float(update_interval),
            float(timeout_s),
            progress is not None,
            *adaptive_and_time,
            poll,
        )
    count = raw["count"]
    n = np.maximum(count, 1).astype(np.float32)[..., None]
    mean, var = _mean_and_variance(raw, n.astype(np.float64))
    combined = mean.astype(np.float32)
    result = RenderResult(
        combined=combined,
        variance=np.maximum(var, 0).astype(np.float32),
        count=count,
        samples=int(raw["samples_done"]),
        cancelled=bool(raw["cancelled"]),
        seconds=float(raw["seconds"]),
        rays=int(raw["rays"]),
        build_seconds=build_seconds if not isinstance(scene, Prepared) else 0.0,
        warnings=list(prepared.warnings),
        backend=resolved,
        first_sample=first_sample,
        time_limited=bool(raw["time_limited"]),
        converged=bool(raw["converged"]),
    )
    if passes:
        if "depth" in passes:
            result.depth = raw["depth"]
        if "normal" in passes:
            result.normal = (raw["normal_sum"] / n).astype(np.float32)
        if "albedo" in passes:
            result.albedo = (raw["albedo_sum"] / n).astype(np.float32)
    if progress is not None:
        progress(ProgressUpdate(result.samples, samples, result.seconds, result.rays, combined))
    return result
