"""Render settings and passes, read from scene.fast_lerp and the view layer."""

from dataclasses import dataclass


@dataclass(frozen=True)
class Sampling:
    """The sampling of a final or a viewport render, as Cycles' Sampling panel."""

    samples: int
    adaptive: bool
    adaptive_threshold: float  # Cycles' Noise Threshold; 0: automatic
    adaptive_min_samples: int  # 0: automatic
    time_limit: float  # seconds, 0: none
    denoise: bool

    def kernel_options(self) -> dict:
        """fastlerp_kernel.render's samples, adaptive sampling and time limit."""
        threshold = 0.0
        if self.adaptive:  # Cycles: threshold 0 is max(0.001, 1 / samples)
            threshold = self.adaptive_threshold or max(0.001, 1.0 / self.samples)
        return {
            "samples": self.samples,
            "adaptive_threshold": threshold,
            "adaptive_min_samples": self.adaptive_min_samples,
            "time_limit": self.time_limit,
        }


@dataclass(frozen=True)
class RenderSettings:
    """What fastlerp_kernel.render needs besides the scene."""

    final: Sampling
    viewport: Sampling
    max_bounces: int
    diffuse_bounces: int
    glossy_bounces: int
    clamp_direct: float
    clamp_indirect: float
    mode: str
    seed: int
    sampler: str
    light_sampler: str
    backend: str
    threads: int
    transparent: bool
    denoising_passes: str = "RGB_ALBEDO_NORMAL"
    denoising_prefilter: str = "ACCURATE"

    @property
    def samples(self) -> int:
        return self.final.samples

    @property
    def preview_samples(self) -> int:
        return self.viewport.samples

    def kernel_options(self) -> dict:
        """The keyword arguments of fastlerp_kernel.render shared by final and viewport renders."""
        return {
            "max_bounces": self.max_bounces,
            "diffuse_bounces": self.diffuse_bounces,
            "glossy_bounces": self.glossy_bounces,
            "clamp_direct": self.clamp_direct,
            "clamp_indirect": self.clamp_indirect,
            "mode": self.mode,
            "seed": self.seed,
            "sampler": self.sampler,
            "light_sampler": self.light_sampler,
            "threads": self.threads,
            "backend": self.backend,
        }


@dataclass(frozen=True)
class RenderPass:
    """A render pass: Blender's name, channels and type, and the kernel's pass."""

    name: str
    channels: int
    chan_id: str
    kind: str
    kernel_pass: str


DEPTH = RenderPass("Depth", 1, "Z", "VALUE", "depth")
NORMAL = RenderPass("Normal", 3, "XYZ", "VECTOR", "normal")
DENOISING_NORMAL = RenderPass("Denoising Normal", 3, "XYZ", "VECTOR", "normal")
DENOISING_ALBEDO = RenderPass("Denoising Albedo", 3, "RGB", "COLOR", "albedo")
SAMPLE_COUNT = RenderPass("Debug Sample Count", 1, "X", "VALUE", "sample_count")
NOISY_IMAGE = RenderPass("Noisy Image", 4, "RGBA", "COLOR", "noisy")


def render_settings(scene) -> RenderSettings:
    """The scene's Fast Lerp settings."""
    props = scene.fast_lerp
    device = props.device or "CPU"
    final = Sampling(
        samples=int(props.samples),
        adaptive=bool(props.use_adaptive_sampling),
        adaptive_threshold=float(props.adaptive_threshold),
        adaptive_min_samples=int(props.adaptive_min_samples),
        time_limit=float(props.time_limit),
        denoise=bool(props.use_denoising),
    )
    viewport = Sampling(
        samples=int(props.preview_samples),
        adaptive=bool(props.use_preview_adaptive_sampling),
        adaptive_threshold=float(props.preview_adaptive_threshold),
        adaptive_min_samples=int(props.preview_adaptive_min_samples),
        time_limit=0.0,
        denoise=bool(props.use_preview_denoising),
    )
    return RenderSettings(
        final=final,
        viewport=viewport,
        max_bounces=int(props.max_bounces),
        diffuse_bounces=int(props.diffuse_bounces),
        glossy_bounces=int(props.glossy_bounces),
        clamp_direct=float(props.sample_clamp_direct),
        clamp_indirect=float(props.sample_clamp_indirect),
        mode=props.mode.lower(),
        seed=int(props.seed),
        sampler=props.sampler.lower(),
        light_sampler=props.light_sampler.lower(),
        backend=device.lower() if device.startswith("VULKAN:") else "cpu",  # "vulkan:N"
        threads=int(props.threads),
        transparent=bool(scene.render.film_transparent),
        denoising_passes=props.denoising_input_passes,
        denoising_prefilter=props.denoising_prefilter,
    )


def frame_range(scene) -> tuple[int, int]:
    """The scene's animation frames, first and last (both rendered)."""
    return int(scene.frame_start), int(scene.frame_end)


def render_passes(view_layer, denoise: bool = False) -> list[RenderPass]:
    """The passes beside Combined that the view layer asks for (Noisy Image with ``denoise``)."""
    passes = []
    if view_layer.use_pass_z:
        passes.append(DEPTH)
    if view_layer.use_pass_normal:
        passes.append(NORMAL)
    layer_props = getattr(view_layer, "fast_lerp", None)
    if layer_props is not None and layer_props.denoising_store_passes:
        passes += [DENOISING_NORMAL, DENOISING_ALBEDO]
    if layer_props is not None and layer_props.pass_debug_sample_count:
        passes.append(SAMPLE_COUNT)
    if denoise:
        passes.append(NOISY_IMAGE)
    return passes
