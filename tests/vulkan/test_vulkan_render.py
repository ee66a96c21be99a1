"""The path tracer on Vulkan (render.comp) against the CPU backend: the same images
statistically in both modes (the closed furnace and the GIL test run on both backends in
tests/kernel/), the same random numbers for a
pixel's sample, bit-identical repeats, passes, progress and cancel, and errors that leave
the process usable. Images are tiny: lavapipe runs the shader on two CPU cores."""

from __future__ import annotations

import gc
import time

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel import _core, vulkan
from fastlerp_kernel.procedural import lit_sphere_scene, look_at, quad, sphere_on_plane
from stats import ALPHA, z_test_images

LERP = {"type": "lerp", "color": [0.8, 0.5, 0.3], "smoothness": 0.5}
SPHERE_MATERIALS = {
    "lerp_0.5": LERP,
    "lerp_0.95": {"type": "lerp", "color": [0.9, 0.9, 0.9], "smoothness": 0.95},
    "ggx_0.4": {"type": "ggx", "color": [0.9, 0.8, 0.6], "roughness": 0.4},
}


def _index(backend: str) -> int:
    return int(backend.split(":")[1])


def _lit_scene(material: str, lights: str, width: int = 8, height: int = 8) -> fk.Scene:
    """The scenes of tests/kernel/test_render_modes_agree.py."""
    return lit_sphere_scene(SPHERE_MATERIALS[material], lights, width, height)


# ---- statistical agreement ---------------------------------------------------------

LIT_CASES = [
    (material, lights, mode)
    for material, lights in [
        ("lerp_0.5", "area"),
        ("lerp_0.5", "spot"),
        ("lerp_0.95", "sun"),
        ("lerp_0.95", "point_disk"),
        ("ggx_0.4", "point_sphere"),
        ("ggx_0.4", "world"),
    ]
    for mode in ("nee", "paper")
]


@pytest.mark.parametrize("material,lights,mode", LIT_CASES)
def test_vulkan_and_cpu_converge_to_the_same_image(vk_backend, material, lights, mode):
    prepared = fk.prepare(_lit_scene(material, lights))
    samples = 1024 if mode == "nee" else 4096
    gpu = fk.render(prepared, samples=samples, max_bounces=6, mode=mode, seed=11,
                    backend=vk_backend)  # fmt: skip
    cpu = fk.render(prepared, samples=samples, max_bounces=6, mode=mode, seed=12)
    res = z_test_images(
        gpu.combined[..., :3], gpu.variance, gpu.count[..., None],
        cpu.combined[..., :3], cpu.variance, cpu.count[..., None],
        alpha=ALPHA / len(LIT_CASES),
    )  # fmt: skip
    assert res.passed, f"vulkan and cpu differ: {res.summary()}"
    assert gpu.combined[..., :3].mean() > 1e-3, "the scene must be lit"
    np.testing.assert_array_equal(gpu.combined[..., 3], cpu.combined[..., 3])


# ---- the same random numbers as the CPU --------------------------------------------


@pytest.mark.parametrize("mode", ["nee", "paper"])
def test_same_seed_draws_the_same_paths_as_the_cpu(vk_backend, mode):
    # 13x11 pixels (partial tiles) inside a border: the window offsets the pixel index.
    scene = _lit_scene("lerp_0.5", "area", 13, 11)
    scene.set_film(13, 11, [0.1, 0.2, 0.9, 1.0])
    prepared = fk.prepare(scene)
    gpu = fk.render(prepared, samples=32, mode=mode, seed=5, backend=vk_backend)
    cpu = fk.render(prepared, samples=32, mode=mode, seed=5)
    np.testing.assert_array_equal(gpu.count, cpu.count)
    assert abs(gpu.rays - cpu.rays) <= 0.001 * cpu.rays, (gpu.rays, cpu.rays)
    # float32 differences of the two compilers may turn a rare path: nearly every
    # pixel matches to float precision, and the image as a whole very closely.
    close = np.isclose(gpu.combined, cpu.combined, rtol=1e-3, atol=1e-4)
    assert close.mean() > 0.98, f"{close.mean():.3f} of the values agree"
    assert abs(gpu.combined.mean() - cpu.combined.mean()) < 1e-3 * cpu.combined.mean()


def test_a_sample_range_draws_the_cpus_samples_of_that_range(vk_backend):
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area", 13, 11))
    gpu = fk.render(prepared, samples=8, first_sample=24, seed=5, backend=vk_backend)
    cpu = fk.render(prepared, samples=8, first_sample=24, seed=5)
    start = fk.render(prepared, samples=8, seed=5)
    close = np.isclose(gpu.combined, cpu.combined, rtol=1e-3, atol=1e-4)
    assert close.mean() > 0.98, f"{close.mean():.3f} of the values agree"
    assert np.isclose(gpu.combined, start.combined, rtol=1e-3, atol=1e-4).mean() < 0.5


def test_the_dispatch_plan_of_a_gpu_gives_the_same_image_however_it_splits(vk_backend):
    # What a hardware device gets (4 slots here, several samples per invocation and
    # dispatch, tile rows split), run on this device at small sizes: the sums of a pixel
    # do not depend on the split, and the paths are the CPU's.
    index = _index(vk_backend)
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area", 16, 24))
    results = []
    try:
        for first_paths, max_paths in [(4096, 8192), (128, 256)]:
            _core.vk_plan_as_hardware(index, 4 * 16 * 24, first_paths, max_paths)
            results.append(fk.render(prepared, samples=96, seed=5, backend=vk_backend))
    finally:
        _core.vk_plan_as_hardware(index, 0, 0, 0)
    a, b = results
    for field in ("combined", "variance", "count"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    assert a.rays == b.rays
    cpu = fk.render(prepared, samples=96, seed=5)
    np.testing.assert_array_equal(a.count, cpu.count)
    assert abs(a.rays - cpu.rays) <= 0.001 * cpu.rays, (a.rays, cpu.rays)
    assert np.isclose(a.combined, cpu.combined, rtol=1e-3, atol=1e-4).mean() > 0.98


def test_same_seed_gives_the_same_image_on_vulkan_twice_and_other_seeds_differ(vk_backend):
    prepared = fk.prepare(_lit_scene("ggx_0.4", "area", 12, 10))
    passes = ("depth", "normal", "albedo")
    a = fk.render(prepared, samples=64, seed=3, backend=vk_backend, passes=passes)
    b = fk.render(prepared, samples=64, seed=3, backend=vk_backend, passes=passes)
    c = fk.render(prepared, samples=64, seed=4, backend=vk_backend)
    for field in ("combined", "variance", "count", "depth", "normal", "albedo"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    assert a.rays == b.rays
    assert not np.array_equal(a.combined, c.combined)


def test_passes_match_the_cpu(vk_backend):
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area", 12, 10))
    passes = ("depth", "normal", "albedo")
    gpu = fk.render(prepared, samples=16, seed=2, backend=vk_backend, passes=passes)
    cpu = fk.render(prepared, samples=16, seed=2, passes=passes)
    np.testing.assert_allclose(gpu.depth, cpu.depth, rtol=1e-5)
    np.testing.assert_allclose(gpu.normal, cpu.normal, atol=1e-5)
    np.testing.assert_allclose(gpu.albedo, cpu.albedo, atol=1e-6)
    assert np.isfinite(gpu.depth).all() and gpu.depth.max() == cpu.depth.max()
    plain = fk.render(prepared, samples=1, backend=vk_backend)
    assert plain.depth is None and plain.normal is None and plain.albedo is None


def test_exact_radiance_of_a_visible_emitter(vk_backend):
    scene = fk.Scene()
    m = scene.add_material({"type": "emission", "color": [1.0, 0.5, 0.25], "strength": 4.0})
    v, i = quad(100.0)
    scene.add_mesh(v, i, m)
    scene.set_camera(type="perspective", matrix=look_at((0, 0, 5), (0, 0, 0), (0, 1, 0)))
    scene.set_film(8, 8)
    for mode in ("nee", "paper"):
        r = fk.render(scene, samples=4, mode=mode, backend=vk_backend)
        np.testing.assert_allclose(r.combined[..., :3], np.broadcast_to([4, 2, 1], (8, 8, 3)), 1e-6)


# ---- progress, cancel, the GIL -------------------------------------------------------


def _samples(device: dict, software: int, hardware: int) -> int:
    """Samples that make a render of a few passes: a GPU's first pass holds 2^18 paths."""
    return software if device["is_software"] else hardware


def test_progress_reports_partial_images_and_the_final_one(vk_backend, vk_device):
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area", 12, 10))
    samples = _samples(vk_device, 2000, 200_000)
    updates = []
    result = fk.render(prepared, samples=samples, update_interval=0.0, backend=vk_backend,
                       progress=updates.append)  # fmt: skip
    assert len(updates) >= 3
    done = [u.samples_done for u in updates]
    assert done == sorted(done) and done[-1] == samples and done[0] < samples
    assert all(u.image.shape == (10, 12, 4) and np.isfinite(u.image).all() for u in updates)
    assert all(u.samples_total == samples for u in updates)
    np.testing.assert_array_equal(updates[-1].image, result.combined)


def test_cancel_returns_within_half_a_second_with_a_valid_partial_image(vk_backend):
    prepared = fk.prepare(sphere_on_plane(LERP, 64, 48, rings=16))
    asked, polls = [], []

    def should_cancel():
        polls.append(time.perf_counter())
        if not asked and polls[-1] - start > 0.6:
            asked.append(polls[-1])
        return bool(asked)

    start = time.perf_counter()
    result = fk.render(prepared, samples=100000, max_bounces=50, backend=vk_backend,
                       should_cancel=should_cancel)  # fmt: skip
    returned = time.perf_counter()
    assert result.cancelled and asked
    assert returned - asked[0] < 0.5, f"cancel took {returned - asked[0]:.3f} s"
    gaps = np.diff([p for p in polls if p > start + 0.2])
    assert gaps.size and np.median(gaps) < 0.05, f"should_cancel polled every {gaps} s"
    assert result.samples < 100000 and np.isfinite(result.combined).all()
    assert result.count.min() >= result.samples and result.count.max() > 0
    lit = result.count > 0
    np.testing.assert_array_less(0.0, result.combined[lit][..., 3] + 1.0)
    again = fk.render(prepared, samples=2, seed=1, backend=vk_backend)
    assert not again.cancelled and again.samples == 2 and (again.count == 2).all()


def test_an_exception_in_a_callback_stops_the_render_and_propagates(vk_backend):
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area"))

    def boom(update):
        raise KeyError("from the callback")

    with pytest.raises(KeyError, match="from the callback"):
        fk.render(prepared, samples=5000, progress=boom, update_interval=0.0, backend=vk_backend)
    assert fk.render(prepared, samples=1, backend=vk_backend).samples == 1


# ---- the scene's upload -----------------------------------------------------------------


def test_a_prepared_scene_is_uploaded_once_and_freed_with_it(vk_backend):
    index = _index(vk_backend)
    gc.collect()
    before = _core.vk_resident_count(index)
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area"))
    fk.render(prepared, samples=1, backend=vk_backend)
    assert _core.vk_resident_count(index) == before + 1
    fk.render(prepared, samples=1, backend=vk_backend, mode="paper")
    assert _core.vk_resident_count(index) == before + 1, "a second render re-uploaded"
    del prepared
    gc.collect()
    assert _core.vk_resident_count(index) == before


# ---- errors ------------------------------------------------------------------------------


def test_a_scene_beyond_max_storage_buffer_range_raises_a_limit_error(vk_backend):
    index = _index(vk_backend)
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area"))  # 962 triangles: 45 KiB of corners
    _core.vk_limit_storage_range(index, 16 << 10)
    try:
        t0 = time.perf_counter()
        with pytest.raises(vulkan.VulkanLimitError, match="maxStorageBufferRange") as err:
            fk.render(prepared, samples=1, backend=vk_backend)
        assert time.perf_counter() - t0 < 2.0
        assert "the scene's" in str(err.value) and "backend='cpu'" in str(err.value)
    finally:
        _core.vk_limit_storage_range(index, 0)
    assert fk.render(prepared, samples=1, backend=vk_backend).samples == 1


def test_an_image_beyond_max_storage_buffer_range_raises_a_limit_error(vk_backend):
    index = _index(vk_backend)
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area", 64, 64))  # 320 KiB of accumulators
    _core.vk_limit_storage_range(index, 200 << 10)
    try:
        with pytest.raises(vulkan.VulkanLimitError, match="accumulators"):
            fk.render(prepared, samples=1, backend=vk_backend)
    finally:
        _core.vk_limit_storage_range(index, 0)
    assert fk.render(prepared, samples=1, backend=vk_backend).samples == 1


def test_a_timeout_during_a_render_is_reported_and_the_next_render_works(vk_backend):
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area"))
    fk.render(prepared, samples=1, backend=vk_backend)  # the scene is on the device
    with pytest.raises(vulkan.VulkanTimeoutError, match="did not finish within"):
        fk.render(prepared, samples=4096, backend=vk_backend, timeout_s=1e-6)
    r = fk.render(prepared, samples=8, seed=1, backend=vk_backend)
    assert r.samples == 8 and np.isfinite(r.combined).all()


def test_a_device_lost_during_a_render_is_reported_and_the_next_render_works(vk_backend):
    index = _index(vk_backend)
    prepared = fk.prepare(_lit_scene("lerp_0.5", "area"))
    reference = fk.render(prepared, samples=8, seed=1, backend=vk_backend)
    seen = []

    def lose_the_device(update):
        if not seen:  # after the first pass, from inside the render
            seen.append(update.samples_done)
            _core.vk_simulate_device_lost(index)

    with pytest.raises(vulkan.VulkanDeviceLostError, match="VK_ERROR_DEVICE_LOST"):
        fk.render(prepared, samples=100_000, backend=vk_backend, progress=lose_the_device,
                  update_interval=0.0)  # fmt: skip
    assert seen and seen[0] < 100_000
    again = fk.render(prepared, samples=8, seed=1, backend=vk_backend)
    np.testing.assert_array_equal(again.combined, reference.combined)


def test_paths_cut_short_by_the_driver_raise_instead_of_a_wrong_image(vk_backend, vk_device):
    # 20,000 point lights in a cluster on the camera's line of sight: their boxes in the
    # light tree overlap, so every camera ray visits all of them. llvmpipe ends an
    # invocation group's loops after 65535 iterations; a hardware device renders the scene.
    scene = sphere_on_plane({"type": "diffuse", "color": [0.5] * 3}, 8, 8, rings=8)
    xyz = np.random.default_rng(1).uniform(-0.05, 0.05, (20000, 3)) + [0.0, -3.0, 1.7]
    scene.lights = [{"type": "point", "position": [float(c) for c in p], "power": 1.0,
                     "radius": 0.5} for p in xyz]  # fmt: skip
    prepared = fk.prepare(scene)
    if vk_device["is_software"]:
        with pytest.raises(vulkan.VulkanLimitError, match="cut short.*backend='cpu'"):
            fk.render(prepared, samples=1, max_bounces=2, backend=vk_backend)
    else:
        r = fk.render(prepared, samples=1, max_bounces=2, backend=vk_backend)
        cpu = fk.render(prepared, samples=1, max_bounces=2)
        assert abs(r.rays - cpu.rays) <= 0.01 * cpu.rays
    assert fk.render(_lit_scene("lerp_0.5", "area"), samples=1, backend=vk_backend).samples == 1


@pytest.mark.parametrize("bad, match", [({"timeout_s": 0}, "timeout_s"),
                                        ({"backend": "vulkan:99"}, "no Vulkan device 99"),
                                        ({"backend": 3}, "backend")])  # fmt: skip
def test_bad_vulkan_arguments_raise_value_error(vk_backend, bad, match):
    args = {"samples": 1, "backend": vk_backend, **bad}
    with pytest.raises(ValueError, match=match):
        fk.render(_lit_scene("lerp_0.5", "area"), **args)


# ---- textures, depth of field, shader mixes, environment maps ---------------------


def _assert_backends_agree(prepared, vk_backend, samples, max_bounces, label):
    """The Vulkan and CPU renders of ``prepared`` converge to the same image, and the
    same seed draws nearly the same paths on both."""
    gpu = fk.render(prepared, samples=samples, max_bounces=max_bounces, seed=4, backend=vk_backend)
    cpu = fk.render(prepared, samples=samples, max_bounces=max_bounces, seed=5)
    res = z_test_images(
        gpu.combined[..., :3], gpu.variance, gpu.count[..., None],
        cpu.combined[..., :3], cpu.variance, cpu.count[..., None], alpha=ALPHA,
    )  # fmt: skip
    assert res.passed, f"vulkan and cpu differ on {label}: {res.summary()}"
    same = fk.render(prepared, samples=16, max_bounces=max_bounces, seed=5, backend=vk_backend)
    ref = fk.render(prepared, samples=16, max_bounces=max_bounces, seed=5)
    assert np.isclose(same.combined, ref.combined, rtol=1e-3, atol=1e-4).mean() > 0.98
    return cpu


def test_textured_glossy_and_diffuse_render_on_vulkan_as_on_the_cpu(vk_backend):
    # An sRGB gradient on the colour (bilinear, mapped, clipped) and a Non-Color
    # checker channel on the roughness (closest), under the white world.
    from fastlerp_kernel.procedural import checker_image, textured_plane_scene

    gradient = np.zeros((4, 6, 4), np.uint8)
    gradient[..., 0] = np.linspace(10, 250, 6, dtype=np.uint8)[None, :]
    gradient[..., 1] = np.linspace(240, 30, 4, dtype=np.uint8)[:, None]
    gradient[..., 3] = 255
    color = {"texture": 0, "mapping": [[1.3, 0, 0, -0.1], [0, 1.2, 0, -0.1]], "extension": "clip"}
    scene = textured_plane_scene(
        {"type": "ggx", "color": color, "roughness": {"texture": 1, "channel": "r",
                                                       "interpolation": "closest"}},
        gradient, "srgb", 8, 8,
    )  # fmt: skip
    scene.add_texture(checker_image(2), "non-color")
    cpu = _assert_backends_agree(fk.prepare(scene), vk_backend, 512, 2, "the textured plane")
    assert cpu.combined[..., :3].std() > 0.05, "the texture must show"


def test_depth_of_field_and_a_shader_mix_render_on_vulkan_as_on_the_cpu(vk_backend):
    # A lit sphere on a plane through a six-bladed, anamorphic lens focused in front of
    # it, the sphere a textured-free Mix of Glossy and Fast Lerp inside an Add.
    mix = {
        "type": "mix",
        "factor": 0.4,
        "a": SPHERE_MATERIALS["ggx_0.4"],
        "b": {"type": "add", "a": LERP, "b": {"type": "diffuse", "color": [0.1, 0.1, 0.2]}},
    }
    scene = lit_sphere_scene(mix, "area", 8, 8)
    cam = dict(scene.camera, aperture_radius=0.15, focus_distance=2.0, aperture_blades=6,
               aperture_rotation=0.4, aperture_ratio=1.5)  # fmt: skip
    scene.set_camera(**cam)
    cpu = _assert_backends_agree(fk.prepare(scene), vk_backend, 1024, 4, "depth of field")
    assert cpu.combined[..., :3].mean() > 1e-3


def test_an_environment_map_renders_on_vulkan_as_on_the_cpu(vk_backend):
    # The kernel suite's HDRI scene (tests/kernel/test_environment.py): NEE from the
    # luminance table and the map's lookup, on both backends.
    px = np.zeros((16, 32, 4), np.float32)
    px[..., :3] = [0.05, 0.07, 0.1]
    px[..., 3] = 1
    px[11:13, 5:7, :3] = [40.0, 32.0, 25.0]
    scene = lit_sphere_scene(SPHERE_MATERIALS["ggx_0.4"], "area", 8, 8)
    scene.lights = []
    tex = scene.add_texture(px, "linear", "sky")
    scene.set_world([0, 0, 0], 1.5, texture=tex, rotation=0.7)
    cpu = _assert_backends_agree(fk.prepare(scene), vk_backend, 1024, 2, "the environment map")
    assert cpu.combined[..., :3].mean() > 1e-3


def test_principled_layers_and_multiscatter_ggx_render_on_vulkan_as_on_the_cpu(vk_backend):
    # The sphere a Mix by Metallic of Principled's dielectric layer and an F82-Tint metal,
    # mixed with a Multiscatter Glossy and a dielectric whose specular lobe is Fast Lerp's:
    # every branch of principled.h and its tables on both backends.
    principled = {
        "type": "mix",
        "factor": 0.4,
        "a": {"type": "dielectric", "color": [0.7, 0.3, 0.1], "roughness": 0.3, "ior": 1.6,
              "specular_ior_level": 0.7, "specular_tint": [1.0, 0.8, 0.6]},
        "b": {"type": "metal", "color": [0.9, 0.6, 0.5], "roughness": 0.5,
              "specular_tint": [0.8, 0.9, 1.0]},
    }  # fmt: skip
    others = {
        "type": "mix",
        "factor": 0.5,
        "a": {"type": "ggx", "color": [0.8, 0.8, 0.9], "roughness": 0.7, "multiscatter": True},
        "b": {"type": "dielectric", "color": [0.2, 0.5, 0.3], "roughness": 0.4, "smoothness": 0.6},
    }
    scene = lit_sphere_scene({"type": "mix", "factor": 0.5, "a": principled, "b": others}, "area")
    cpu = _assert_backends_agree(fk.prepare(scene), vk_backend, 1024, 3, "the Principled layers")
    assert cpu.combined[..., :3].mean() > 1e-3


def test_variance_of_a_bright_pixel_on_vulkan_is_its_noise_variance(vk_backend):
    """tests/kernel/test_variance_of_bright_pixels.py on Vulkan: the slots' shifted sums,
    re-centred when summed, keep a bright pixel's tiny variance, and the CPU's."""
    from kernel.test_variance_of_bright_pixels import (
        assert_variance_does_not_depend_on_the_offset,
        edge_scene,
    )

    assert_variance_does_not_depend_on_the_offset(vk_backend)
    kw = {"samples": 64, "max_bounces": 0, "seed": 3}
    gpu = fk.render(edge_scene(1000.0), backend=vk_backend, **kw)
    cpu = fk.render(edge_scene(1000.0), **kw)
    np.testing.assert_allclose(gpu.variance, cpu.variance, rtol=1e-4)
