"""The measured material on Vulkan (render.comp reads the measured pool at binding 17):
a sphere of a tabulated BRDF renders the CPU's image statistically in both modes, and a
render repeats bit-identically; two measured materials in one scene each find their own
block of the pool."""

from __future__ import annotations

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel import _core, merl
from fastlerp_kernel.procedural import lit_sphere_scene
from stats import ALPHA, z_test_images

CASES = [("plastic", "area", "nee"), ("plastic", "area", "paper"), ("copper", "sun", "nee")]


@pytest.fixture(scope="module")
def brdfs():
    return {
        "plastic": merl.make(merl.plastic((0.6, 0.2, 0.1), alpha=0.05)),
        "copper": merl.make(merl.ggx(0.09, f0=(0.95, 0.64, 0.54))),
    }


def assert_same(gpu, cpu, n_tests, what):
    res = z_test_images(
        gpu.combined[..., :3], gpu.variance, gpu.count[..., None],
        cpu.combined[..., :3], cpu.variance, cpu.count[..., None],
        alpha=ALPHA / n_tests,
    )  # fmt: skip
    assert res.passed, f"{what}: {res.summary()}"
    assert cpu.combined[..., :3].mean() > 1e-2, "the scene must be lit"


@pytest.mark.parametrize("brdf,lights,mode", CASES)
def test_vulkan_and_cpu_render_the_measured_material_alike(vk_backend, brdfs, brdf, lights, mode):
    scene = lit_sphere_scene({"type": "measured", "brdf": brdfs[brdf]}, lights)
    prepared = fk.prepare(scene)
    samples = 512 if mode == "nee" else 2048
    gpu = fk.render(prepared, samples=samples, max_bounces=4, mode=mode, seed=21,
                    backend=vk_backend)  # fmt: skip
    cpu = fk.render(prepared, samples=samples, max_bounces=4, mode=mode, seed=22)
    assert_same(gpu, cpu, len(CASES) + 1, f"{brdf} under {lights}, {mode}")
    again = fk.render(prepared, samples=samples, max_bounces=4, mode=mode, seed=21,
                      backend=vk_backend)  # fmt: skip
    assert np.array_equal(gpu.combined, again.combined)


def test_two_measured_materials_each_read_their_own_block(vk_backend, brdfs):
    """The plane is copper and the sphere plastic: the pool holds two blocks."""
    scene = lit_sphere_scene({"type": "measured", "brdf": brdfs["plastic"]}, "area")
    scene.materials[1] = {"type": "measured", "brdf": brdfs["copper"]}
    prepared = fk.prepare(scene)
    assert prepared.core.measured_bytes == 2 * _core.MEASURED_FLOATS * 4
    gpu = fk.render(prepared, samples=512, max_bounces=4, seed=23, backend=vk_backend)
    cpu = fk.render(prepared, samples=512, max_bounces=4, seed=24)
    assert_same(gpu, cpu, len(CASES) + 1, "two measured materials")
