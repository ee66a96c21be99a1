"""Parity of the shared sampling functions: the Vulkan parity shader against the CPU API.

Same keys (sample index i, block 0, seed) on both sides, compared one to one:
- uniforms: bit-identical (integer hash, exact float conversion);
- directions: within 1e-5, except where the float32 math itself is ill-conditioned, which
  is measured per sample (below);
- pdf and weight of a sample: within 1e-5 relative (absolute below 1) once the difference
  of the two directions is carried through the float64 formula of that pdf or weight;
- ggx_pdf, ggx_eval: within 1e-5 relative (absolute below 1) at every direction;
- lerp_pdf: within 1e-5 where its float32 quadrature is well-conditioned (normal incidence
  away from the mirror peak, and s in {0, 1e-7, 1}); everywhere else as accurate as the
  CPU's, against a float64 evaluation of the same quadrature (kernel_rules_float64.py).

Sensitivity of a sample: how far the CPU direction moves when one of its uniforms moves by
one step of the generator (2^-24), the largest of those moves. Near u2 -> 1 of the GGX
visible-normal cap, for example, sqrt(1 - z^2) cancels, and a one-ulp difference in z (the
GPU's sin, sqrt and rounding are not glibc's) moves the direction by ~1e-5. A direction may
differ by up to 1e-5 + SENSITIVITY_FACTOR x its sensitivity.
"""

from __future__ import annotations

import fastlerp_kernel as fk
import kernel_rules_float64 as f64
import numpy as np
import pytest
from fastlerp_kernel import _core, vulkan
from fastlerp_kernel._checks import unit_directions, unit_vector

TOL = 1e-5
SENSITIVITY_FACTOR = 16.0
HORIZON = 1e-6  # flags may differ only for directions this close to the tangent plane
LERP_PDF_ACCURACY_FACTOR = 10.0  # GPU error quantiles vs CPU error quantiles (lerp_pdf)
U_STEP = np.float32(2.0**-24)
COUNT = 8192
SEEDS = (0, 0x0123_4567_89AB_CDEF, (1 << 64) - 1)


def _incidence(theta_deg: float) -> list[float]:
    t = np.radians(theta_deg)
    return [float(np.sin(t)), 0.0, float(np.cos(t))]


WO = {
    "normal": [0.0, 0.0, 1.0],
    "30deg": _incidence(30.0),
    "60deg": _incidence(60.0),
    "85deg": _incidence(85.0),
    "89.9deg": _incidence(89.9),
    "grazing": [1.0, 0.0, 1e-7],
    "below": [0.3, 0.2, -0.9],
    "below_grazing": [0.6, -0.8, -1e-7],
    "unnormalised": [3.0, 4.0, 12.0],
}
S_VALUES = (0.0, 1e-7, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 1.0 - 1e-7, 1.0)
ALPHAS = (0.0, 1e-4, 0.01, 0.1, 0.5, 1.0)


def _unit(wo) -> np.ndarray:
    return unit_vector("wo", wo)


def _uniforms(count: int, seed: int) -> np.ndarray:
    words = fk.uniform_hash(count, 0, seed)
    return ((words >> 8).astype(np.float32) * U_STEP).astype(np.float32)


def _sensitivity(lobe: int, wo, param: float, u: np.ndarray) -> np.ndarray:
    """Largest move of the CPU direction when one uniform moves by one generator step."""
    base = _core.cpu_sample_at(lobe, wo, param, u)[0]
    worst = np.zeros(len(u))
    for j in range(3 if lobe == fk.LOBE_LERP else 2):
        for step in (-U_STEP, U_STEP):
            moved = u.copy()
            moved[:, j] = np.clip(moved[:, j] + step, 0.0, 1.0 - U_STEP)
            dirs = _core.cpu_sample_at(lobe, wo, param, np.ascontiguousarray(moved))[0]
            worst = np.maximum(worst, np.abs(dirs - base).max(axis=1))
    return worst


def _scale(x: np.ndarray) -> np.ndarray:
    return np.maximum(1.0, np.abs(x.astype(np.float64)))


def _check_directions(lobe, wo, param, seed, gpu_dirs, cpu_dirs, what) -> None:
    err = np.abs(gpu_dirs.astype(np.float64) - cpu_dirs).max(axis=1)
    off = np.flatnonzero(err > TOL)
    if off.size == 0:
        return
    sens = _sensitivity(lobe, wo, param, _uniforms(len(err), seed)[off])
    bad = off[err[off] > TOL + SENSITIVITY_FACTOR * sens]
    assert bad.size == 0, (
        f"{what}: {bad.size} of {len(err)} directions differ by more than {TOL} + "
        f"{SENSITIVITY_FACTOR} x their sensitivity; worst {err[bad].max():.3e} "
        f"(sensitivity {sens[np.isin(off, bad)].max():.3e}) at sample {bad[0]}: "
        f"gpu {gpu_dirs[bad[0]]} cpu {cpu_dirs[bad[0]]}"
    )


def _check_flags(gpu_flags, cpu_flags, cpu_dirs, what) -> np.ndarray:
    """Asserts the flags agree except next to the horizon; returns where they agree."""
    same = gpu_flags == cpu_flags
    near = np.abs(cpu_dirs[:, 2]) < HORIZON
    assert np.all(same | near), f"{what}: flags differ at samples {np.flatnonzero(~same)[:8]}"
    return same


def _check_propagated(name, gpu, cpu, f64_gpu_dir, f64_cpu_dir, what) -> None:
    """gpu ~ cpu within TOL, after the float64 change of the quantity between the two dirs."""
    err = np.abs(gpu.astype(np.float64) - cpu)
    allowed = TOL * _scale(cpu) + 2.0 * np.abs(f64_gpu_dir - f64_cpu_dir)
    bad = np.flatnonzero(err > allowed)
    assert bad.size == 0, (
        f"{what}: {name} differs at {bad.size} samples; worst {err[bad].max():.3e} at "
        f"{bad[0]} (gpu {gpu[bad[0]]}, cpu {cpu[bad[0]]}, allowed {allowed[bad[0]]:.3e})"
    )


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("block", (0, 1, 7, (1 << 32) - 1))
def test_uniforms_are_bit_identical(vk_backend, seed, block):
    words, uniforms = vulkan.uniforms(COUNT, block, seed, backend=vk_backend)
    assert words.dtype == np.uint32 and uniforms.dtype == np.float32
    assert np.array_equal(words, fk.uniform_hash(COUNT, block, seed))
    expected = (words >> 8).astype(np.float32) * U_STEP
    assert np.array_equal(uniforms.view(np.uint32), expected.view(np.uint32))


def test_uniforms_over_several_dispatches_are_bit_identical(vk_backend):
    count = 300_001  # more than one dispatch of 4096 workgroups of 64
    words, _ = vulkan.uniforms(count, 3, SEEDS[1], backend=vk_backend)
    assert np.array_equal(words, fk.uniform_hash(count, 3, SEEDS[1]))


@pytest.mark.parametrize("wo_name", list(WO))
@pytest.mark.parametrize("s", S_VALUES)
def test_lerp_samples_match(vk_backend, s, wo_name):
    wo, seed, what = WO[wo_name], SEEDS[1], f"lerp s={s} wo={wo_name}"
    g_dirs, g_pdf, g_weight, g_flags = vulkan.sample_records(
        fk.LOBE_LERP, wo, s, COUNT, seed, backend=vk_backend
    )
    c_dirs, c_pdf, c_weight, c_flags = fk.sample_records(fk.LOBE_LERP, wo, s, COUNT, seed)
    _check_flags(g_flags, c_flags, c_dirs, what)
    _check_directions(fk.LOBE_LERP, _unit(wo), s, seed, g_dirs, c_dirs, what)
    assert np.array_equal(g_weight, c_weight), what
    flip = -1.0 if _unit(wo)[2] < 0 else 1.0
    _check_propagated(
        "pdf",
        g_pdf,
        c_pdf,
        np.where(s <= 0, np.maximum(flip * g_dirs[:, 2].astype(np.float64), 0) / np.pi, 0),
        np.where(s <= 0, np.maximum(flip * c_dirs[:, 2].astype(np.float64), 0) / np.pi, 0),
        what,
    )


@pytest.mark.parametrize("wo_name", list(WO))
@pytest.mark.parametrize("alpha", ALPHAS)
def test_ggx_samples_match(vk_backend, alpha, wo_name):
    wo, seed, what = WO[wo_name], SEEDS[2], f"ggx alpha={alpha} wo={wo_name}"
    g_dirs, g_pdf, g_weight, g_flags = vulkan.sample_records(
        fk.LOBE_GGX, wo, alpha, COUNT, seed, backend=vk_backend
    )
    c_dirs, c_pdf, c_weight, c_flags = fk.sample_records(fk.LOBE_GGX, wo, alpha, COUNT, seed)
    same = _check_flags(g_flags, c_flags, c_dirs, what)
    _check_directions(fk.LOBE_GGX, _unit(wo), alpha, seed, g_dirs, c_dirs, what)
    smooth = same & (c_flags == fk.SAMPLE_REFLECT)  # a density and a weight to compare
    other = same & ~smooth
    assert np.array_equal(g_pdf[other], c_pdf[other]), what
    assert np.array_equal(g_weight[other], c_weight[other]), what
    if smooth.any():
        a32 = float(np.float32(alpha))
        pdf_g, weight_g = f64.ggx_pdf_weight(_unit(wo), a32, g_dirs[smooth])
        pdf_c, weight_c = f64.ggx_pdf_weight(_unit(wo), a32, c_dirs[smooth])
        _check_propagated("pdf", g_pdf[smooth], c_pdf[smooth], pdf_g, pdf_c, what)
        _check_propagated("weight", g_weight[smooth], c_weight[smooth], weight_g, weight_c, what)


def _directions(wo, sampled: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Uniform directions over the sphere (both sides of the surface) plus `sampled` ones."""
    v = rng.normal(size=(4096, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    return unit_directions("dirs", np.concatenate([v, sampled]))


@pytest.mark.parametrize("wo_name", list(WO))
@pytest.mark.parametrize("alpha", ALPHAS)
def test_ggx_pdf_and_eval_match(vk_backend, alpha, wo_name):
    wo, what = WO[wo_name], f"ggx alpha={alpha} wo={wo_name}"
    rng = np.random.default_rng(17)
    dirs = _directions(wo, fk.sample_ggx(wo, alpha, 4096, SEEDS[0])[0], rng)
    for name, gpu_fn, cpu_fn in (
        ("ggx_pdf", vulkan.ggx_pdf, fk.ggx_pdf),
        ("ggx_eval", vulkan.ggx_eval, fk.ggx_eval),
    ):
        gpu = gpu_fn(wo, alpha, dirs, backend=vk_backend)
        cpu = cpu_fn(wo, alpha, dirs)
        err = np.abs(gpu.astype(np.float64) - cpu) / _scale(cpu)
        assert err.max() <= TOL, f"{what}: {name} off by {err.max():.3e} at {dirs[err.argmax()]}"


def _lerp_pdf_pair(vk_backend, wo, s, rng):
    dirs = _directions(wo, fk.sample_lerp(wo, s, 4096, SEEDS[0]), rng)
    return dirs, vulkan.lerp_pdf(wo, s, dirs, backend=vk_backend), fk.lerp_pdf(wo, s, dirs)


@pytest.mark.parametrize("s", S_VALUES)
def test_lerp_pdf_matches_at_normal_incidence_away_from_the_peak(vk_backend, s):
    dirs, gpu, cpu = _lerp_pdf_pair(vk_backend, WO["normal"], s, np.random.default_rng(23))
    away = np.arccos(np.clip(dirs[:, 2], -1.0, 1.0)) > 0.02  # the mirror of wo is +z
    err = np.abs(gpu.astype(np.float64) - cpu) / _scale(cpu)
    assert err[away].max() <= TOL, f"s={s}: lerp_pdf off by {err[away].max():.3e}"


@pytest.mark.parametrize("wo_name", list(WO))
@pytest.mark.parametrize("s", (0.0, 1e-7, 1.0))
def test_lerp_pdf_matches_at_the_extremes_of_s(vk_backend, s, wo_name):
    dirs, gpu, cpu = _lerp_pdf_pair(vk_backend, WO[wo_name], s, np.random.default_rng(29))
    err = np.abs(gpu.astype(np.float64) - cpu) / _scale(cpu)
    assert err.max() <= TOL, f"s={s} wo={wo_name}: lerp_pdf off by {err.max():.3e}"


@pytest.mark.parametrize("wo_name", list(WO))
@pytest.mark.parametrize("s", S_VALUES)
def test_lerp_pdf_is_as_accurate_as_the_cpu(vk_backend, s, wo_name):
    wo = WO[wo_name]
    dirs, gpu, cpu = _lerp_pdf_pair(vk_backend, wo, s, np.random.default_rng(31))
    exact = f64.lerp_pdf(_unit(wo), float(np.float32(s)), dirs)
    err_gpu = np.abs(gpu - exact) / _scale(exact)
    err_cpu = np.abs(cpu - exact) / _scale(exact)
    for q in (0.5, 0.9, 0.99):
        g, c = np.quantile(err_gpu, q), np.quantile(err_cpu, q)
        assert g <= LERP_PDF_ACCURACY_FACTOR * c + 1e-6, (
            f"s={s} wo={wo_name}: the {q:.0%} quantile of the GPU's lerp_pdf error is "
            f"{g:.3e}, the CPU's {c:.3e}"
        )


@pytest.mark.parametrize("sampler", fk.SAMPLERS)
@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize(
    ("pixel", "group", "total"),
    [
        (0, 0, 1),
        (9, 1, 100),
        (65_535, 2, 4096),
        (77, 3, 64),
        (1_000, 4, 513),
        (5, 2046, 256),
        (2**32 - 1, 2001, 3000),
    ],
)
def test_sampler_uniforms_are_bit_identical(vk_backend, sampler, seed, pixel, group, total):
    """sampler.h's uniforms (Sobol: shuffle, generator matrices to dimension 19, Owen
    scrambles, the probes' flipped bits; random: pcg4d) of a pixel's samples 0 <= i < total:
    the same bits on both backends."""
    cpu = fk.sampler_uniforms(sampler, pixel, total, group, seed, total)
    gpu = vulkan.sampler_uniforms(sampler, pixel, total, group, seed, total, backend=vk_backend)
    np.testing.assert_array_equal(gpu, cpu)
