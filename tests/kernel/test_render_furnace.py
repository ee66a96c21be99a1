"""Closed furnace: inside a closed sphere of albedo a and uniform emission Le
every pixel converges to Le / (1 - a), for every material, both modes and both
backends (the CPU and Vulkan: one list of materials for both)."""

import fastlerp_kernel as fk
import pytest
from fastlerp_kernel import merl
from fastlerp_kernel.procedural import closed_furnace
from stats import ALPHA, z_test_images

ALBEDO = 0.5
MATERIALS = [
    {"type": "diffuse"},
    {"type": "lerp", "smoothness": 0.0},
    {"type": "lerp", "smoothness": 0.3},
    {"type": "lerp", "smoothness": 0.9},
    {"type": "lerp", "smoothness": 1.0},
    # Single-scattering GGX loses energy as roughness grows (as Cycles' plain
    # GGX); at roughness 0.1 (alpha 0.01) the loss is below the noise here.
    {"type": "ggx", "roughness": 0.1},
    # a tabulated Lambertian (f = 1/pi in every measured cell) sampled from its tables
    {"type": "measured", "brdf": merl.make(merl.lambert((1.0, 1.0, 1.0)))},
]
CASES = [(m, mode) for m in MATERIALS for mode in ("nee", "paper")]
BACKENDS = 2  # the family: every case on each backend of the `backend` fixture
SAMPLES = 1024


@pytest.mark.parametrize("material,mode", CASES, ids=lambda x: str(x))
def test_closed_furnace_converges_to_le_over_one_minus_albedo(backend, material, mode):
    mat = dict(material, color=[ALBEDO] * 3)
    result = fk.render(
        closed_furnace(mat), samples=SAMPLES, max_bounces=400, mode=mode, seed=7, backend=backend
    )
    assert result.backend == backend and not result.cancelled
    assert (result.count == SAMPLES).all()
    expected = 1.0 / (1.0 - ALBEDO)
    rgb = result.combined[..., :3]
    assert (result.combined[..., 3] == 1.0).all()
    res = z_test_images(
        rgb, result.variance, result.count[..., None], expected, 0.0, 1,
        alpha=ALPHA / (len(CASES) * BACKENDS),
    )  # fmt: skip
    assert res.passed, f"furnace should be {expected} on {backend}: {res.summary()}"
