"""RenderResult.variance of near-constant bright pixels: the per-pixel variance must not
depend on a constant added to every sample. An orthographic camera sees an emissive
half-plane against a constant world; the pixels on the edge mix the two radiances by
where their camera samples fall, so their values are B or B + D, bright (B = 1000) with
tiny noise (D = 0.01). The same render with B = 0 draws the same camera samples (fixed
seed), so its variance, the variance of {0, D}, is the bright render's exactly. In
float32, sum_sq - sum^2 / n of the bright samples cancels (sum_sq ~ n 1e6, its ulp
~ n 0.06 against a variance ~ 2.5e-5); a shifted accumulation (sums of L - K, K the
pixel's first sample) does not. The pixels that see one radiance only have variance
exactly 0, and a merge of sample ranges (each shifted by its own first sample) keeps the
one render's variance."""

from __future__ import annotations

import fastlerp_kernel as fk
import numpy as np
from fastlerp_kernel.procedural import look_at

BRIGHT = 1000.0
STEP = float(np.float32(BRIGHT + 0.01)) - BRIGHT  # exact in float32 on both sides
SIDE = 3  # the middle column straddles the edge x = 0
SAMPLES = 256


def edge_scene(base: float) -> fk.Scene:
    """The world at radiance `base`, the half-plane x < 0 at `base` + STEP."""
    s = fk.Scene()
    s.set_camera(type="orthographic", matrix=look_at((0, 0, 5), (0, 0, 0), (0, 1, 0)),
                 ortho_scale=2.0, clip_start=0.1, clip_end=100.0)  # fmt: skip
    s.set_film(SIDE, SIDE)
    s.set_world([1.0, 1.0, 1.0], base)
    glow = s.add_material({"type": "emission", "color": [1.0, 1.0, 1.0], "strength": base + STEP})
    half = np.array([[-10, -10, 0], [0, -10, 0], [0, 10, 0], [-10, 10, 0]], float)
    s.add_mesh(half, np.array([[0, 1, 2], [0, 2, 3]]), glow)
    return s


def assert_variance_does_not_depend_on_the_offset(backend: str = "cpu") -> None:
    kw = {"samples": SAMPLES, "max_bounces": 0, "seed": 7, "backend": backend}
    dim = fk.render(edge_scene(0.0), **kw)
    bright = fk.render(edge_scene(BRIGHT), **kw)
    # the means are float32 sums over n (within n 2^-24 relative: merge_relative_error)
    np.testing.assert_allclose(bright.combined[..., :3], dim.combined[..., :3] + BRIGHT,
                               rtol=SAMPLES * 2.0**-24)  # fmt: skip
    edge = dim.variance[:, 1]
    assert (edge > 1e-6).all(), f"the edge pixels have noise: {edge[:, 0]}"
    np.testing.assert_allclose(bright.variance[:, 1], edge, rtol=1e-3,
                               err_msg=f"{backend}: variance of B + noise vs of the noise")  # fmt: skip
    sides = bright.variance[:, [0, 2]]
    assert (sides == 0).all(), f"{backend}: constant pixels' variance {sides.max():.3g}, not 0"


def test_variance_of_a_bright_pixel_with_tiny_noise_is_the_noise_variance():
    assert_variance_does_not_depend_on_the_offset("cpu")


def test_merged_sample_ranges_of_a_bright_pixel_keep_its_variance():
    """Each range shifts by its own first sample; the pooled merge is the one render's."""
    prepared = fk.prepare(edge_scene(BRIGHT))
    kw = {"max_bounces": 0, "seed": 7, "total_samples": SAMPLES}
    one = fk.render(prepared, samples=SAMPLES, **kw)
    ranges = [(0, 64), (64, 128), (192, 64)]
    merged = fk.merge_results(
        [fk.render(prepared, samples=n, first_sample=a, **kw) for a, n in ranges]
    )
    assert (one.variance[:, 1] > 1e-6).all()
    np.testing.assert_allclose(merged.variance, one.variance, rtol=1e-4)  # measured: equal
