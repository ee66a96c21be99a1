"""The sampler (sampler.h): Owen-scrambled Sobol by default, independent pcg4d as 'random'.

- the Sobol generator matrices are Joe and Kuo's (scipy's unscrambled Sobol as reference);
- the scrambled points of one pixel and group keep the net structure: every power-of-two
  prefix is stratified in each dimension, and dimensions 0-1 of a 4D pattern (the pixel
  position of the camera group) form a (0, m, 2)-net;
- the primary groups (camera, and the BSDF and light groups of the first two vertices) are
  one 20-dimensional pattern: the pixel position and the first lobe's uniform are jointly a
  (1, m, 3)-net, the two lobes' leading pairs a (2, 8, 4)-net;
- the first vertex's probes are its lobe with leading bits flipped: a sample's four lobes
  lie in four strata of each uniform and of the pair (y, z), and each probe is as
  stratified against the pixel position as the lobe;
- the index mask at the next power of two of the render's samples keeps the first samples a
  permutation of a full net;
- 'random' is today's pcg4d stream (key (pixel, sample * 2048 + group, seed));
- Sobol converges faster than random on a direct-lighting render (RMSE slope over 16-256
  spp at least 0.1 steeper, fixed seeds, against a converged reference);
- render()'s variance stays an honest (conservative) error bar under Sobol.
"""

from __future__ import annotations

import fastlerp_kernel as fk
import numpy as np
import pytest
from fastlerp_kernel import _core
from fastlerp_kernel.packing import pixel_window
from fastlerp_kernel.procedural import lit_sphere_scene, sphere_on_plane
from scipy.stats import qmc
from stats import ALPHA, chi2_test

GROUPS_PER_SAMPLE = 2048  # sampler.h: FL_SAMPLER_GROUPS_PER_SAMPLE
SEEDS = (0, 0x0123_4567_89AB_CDEF, (1 << 64) - 1)


def test_sobol_matrices_are_joe_kuo():
    """Point i of the kernel is point gray(i) of scipy's (gray-code ordered) Sobol, in every
    dimension of the table (the primary pattern's 20)."""
    mine = _core.sobol_points(1 << 12).astype(np.float64) / 2.0**32
    assert mine.shape[1] == 20
    ref = qmc.Sobol(mine.shape[1], scramble=False).random_base2(12)
    i = np.arange(len(ref))
    np.testing.assert_array_equal(mine[i ^ (i >> 1)], ref)


def _is_net(x: np.ndarray, y: np.ndarray, m: int) -> bool:
    """Whether 2^m points form a (0, m, 2)-net in base 2: one point in each elementary box."""
    for k in range(m + 1):
        cells = np.floor(x * (1 << k)).astype(np.int64) * (1 << (m - k)) + np.floor(
            y * (1 << (m - k))
        ).astype(np.int64)
        if len(np.unique(cells)) != 1 << m:
            return False
    return True


def _is_net3(x: np.ndarray, y: np.ndarray, z: np.ndarray, m: int, t: int) -> bool:
    """Whether 2^m points form a (t, m, 3)-net in base 2: 2^t points in each elementary box
    of volume 2^(t - m)."""
    for kx in range(m - t + 1):
        for ky in range(m - t - kx + 1):
            kz = m - t - kx - ky
            cells = (
                (np.floor(x * (1 << kx)).astype(np.int64) << (ky + kz))
                + (np.floor(y * (1 << ky)).astype(np.int64) << kz)
                + np.floor(z * (1 << kz)).astype(np.int64)
            )
            if np.bincount(cells, minlength=1 << (m - t)).min() != 1 << t:
                return False
    return True


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize(
    ("pixel", "group"), [(0, 0), (7, 1), (123_456, 2), (5, 3), (11, 2045), (2**32 - 1, 2001)]
)
def test_scrambled_prefixes_are_stratified_nets(seed, pixel, group):
    m = 8
    u = fk.sampler_uniforms("sobol", pixel, 1 << m, group, seed, 1 << m).astype(np.float64)
    assert u.min() >= 0.0 and u.max() < 1.0
    for k in range(m + 1):  # every power-of-two prefix, every dimension
        for d in range(4):
            cells = np.floor(u[: 1 << k, d] * (1 << k)).astype(np.int64)
            assert np.array_equal(np.sort(cells), np.arange(1 << k)), (k, d)
    if group in (0, 2001):  # Sobol dimensions 0-1: the pixel position, a later 4D pattern
        assert _is_net(u[:, 0], u[:, 1], m), "dimensions 0-1 of Sobol are a (0, m, 2)-net"


@pytest.mark.parametrize("seed", SEEDS)
def test_pixel_position_and_first_lobe_are_stratified_jointly(seed):
    """The camera group's pixel position and the first BSDF group's first uniform are Sobol
    dimensions 0-2 of one pattern, a (1, m, 3)-net (Owen scrambling keeps t), so that a
    highlight crossing a pixel is sampled by position and lobe together; the third vertex's
    BSDF group is a pattern of its own, shuffled apart from the camera's, and is not."""
    m, pixel = 8, 4321
    cam = fk.sampler_uniforms("sobol", pixel, 1 << m, 0, seed, 1 << m).astype(np.float64)
    first = fk.sampler_uniforms("sobol", pixel, 1 << m, 1, seed, 1 << m).astype(np.float64)
    later = fk.sampler_uniforms("sobol", pixel, 1 << m, 5, seed, 1 << m).astype(np.float64)
    assert _is_net3(cam[:, 0], cam[:, 1], first[:, 0], m, 1)
    assert not _is_net3(cam[:, 0], cam[:, 1], later[:, 0], m, 1)


def _is_net_nd(u: np.ndarray, m: int, t: int) -> bool:
    """Whether the 2^m rows of u (columns: dimensions) form a (t, m, s)-net in base 2."""
    s = u.shape[1]
    for ks in np.ndindex(*(m - t + 1,) * s):
        if sum(ks) != m - t:
            continue
        cells = np.zeros(len(u), np.int64)
        for d, k in enumerate(ks):
            cells = (cells << k) + np.floor(u[:, d] * (1 << k)).astype(np.int64)
        if np.bincount(cells, minlength=1 << (m - t)).min() != 1 << t:
            return False
    return True


@pytest.mark.parametrize("seed", SEEDS)
def test_the_second_vertex_is_stratified_with_the_first(seed):
    """The second vertex's BSDF group (group 3) is Sobol dimensions 15-17 of the primary
    pattern: the two lobes' leading pairs (dimensions 2, 3, 15, 16) are a (2, 8, 4)-net, the
    t of Joe and Kuo's matrices there; the third vertex's (group 5), a pattern of its own,
    is not."""
    m, pixel = 8, 99
    first = fk.sampler_uniforms("sobol", pixel, 1 << m, 1, seed, 1 << m).astype(np.float64)
    second = fk.sampler_uniforms("sobol", pixel, 1 << m, 3, seed, 1 << m).astype(np.float64)
    third = fk.sampler_uniforms("sobol", pixel, 1 << m, 5, seed, 1 << m).astype(np.float64)
    assert _is_net_nd(np.column_stack([first[:, :2], second[:, :2]]), m, 2)
    assert not _is_net_nd(np.column_stack([first[:, :2], third[:, :2]]), m, 2)


PROBE_GROUP = 2044  # sampler.h: FL_SAMPLER_GROUP_PROBE


@pytest.mark.parametrize("seed", SEEDS)
def test_a_samples_lobe_and_probes_are_stratified(seed):
    """Probe k's uniforms are the first lobe's with leading bits flipped: in every sample the
    four lobes (the path's and probes 0-2) take the four quarters of x, y and z, and their
    (y, z) pairs are a (0, 2, 2)-net; over the samples each probe is, like the lobe, a
    (1, m, 3)-net with the pixel position, and it is uniform (a full net itself)."""
    m, pixel = 8, 2024
    cam = fk.sampler_uniforms("sobol", pixel, 1 << m, 0, seed, 1 << m).astype(np.float64)
    lobes = np.stack(
        [fk.sampler_uniforms("sobol", pixel, 1 << m, g, seed, 1 << m).astype(np.float64)
         for g in (1, PROBE_GROUP, PROBE_GROUP + 1, PROBE_GROUP + 2)]
    )  # fmt: skip
    quarters = np.floor(lobes[..., :3] * 4).astype(np.int64)  # (lobe, sample, dimension)
    assert (np.sort(quarters, axis=0) == np.arange(4)[:, None, None]).all()
    halves = np.floor(lobes[..., 1:3] * 2).astype(np.int64)
    assert (np.sort(halves[..., 0] * 2 + halves[..., 1], axis=0) == np.arange(4)[:, None]).all()
    for probe in lobes[1:]:
        assert _is_net3(cam[:, 0], cam[:, 1], probe[:, 0], m, 1)
        for d in range(3):
            cells = np.floor(probe[:, d] * (1 << m)).astype(np.int64)
            assert np.array_equal(np.sort(cells), np.arange(1 << m))
    np.testing.assert_array_equal(lobes[1:, :, 3], np.broadcast_to(lobes[0, :, 3], (3, 1 << m)))


def test_index_mask_keeps_a_non_power_of_two_render_a_permutation_of_one_net():
    """A render of 100 samples shuffles within [0, 128): its first 64 are a full net and
    none of its 100 points repeats."""
    u = fk.sampler_uniforms("sobol", 5, 100, 0, 3, 100).astype(np.float64)
    assert len(np.unique(u[:, 0])) == 100
    assert _is_net(u[:64, 0], u[:64, 1], 6)
    full = fk.sampler_uniforms("sobol", 5, 128, 0, 3, 128)
    assert np.array_equal(u, full[:100]), "the shuffle depends only on the power of two"


def test_patterns_differ_between_pixels_groups_and_seeds():
    base = fk.sampler_uniforms("sobol", 1, 64, 1, 0, 64)
    for other in (
        fk.sampler_uniforms("sobol", 2, 64, 1, 0, 64),
        fk.sampler_uniforms("sobol", 1, 64, 3, 0, 64),
        fk.sampler_uniforms("sobol", 1, 64, 1, 1 << 32, 64),
    ):
        assert not np.isin(base, other).all(axis=1).any()


def test_first_samples_are_uniform_over_pixels():
    """Sample 0 of 4096 pixels (a fresh scramble each): chi-square against uniform."""
    u = np.stack([fk.sampler_uniforms("sobol", p, 1, 1, 9, 256)[0] for p in range(4096)])
    for d in range(4):
        counts = np.bincount(np.floor(u[:, d] * 32).astype(int), minlength=32)
        res = chi2_test(counts, np.full(32, len(u) / 32))
        assert res.p_value > ALPHA / 4, res.summary()


@pytest.mark.parametrize("seed", SEEDS)
def test_random_sampler_is_the_pcg4d_stream(seed):
    pixels, group = 300, 5
    for sample in (0, 1, 77):
        words = fk.uniform_hash(pixels, sample * GROUPS_PER_SAMPLE + group, seed)
        expected = (words >> 8).astype(np.float32) * np.float32(2.0**-24)
        got = np.stack(
            [
                fk.sampler_uniforms("random", p, sample + 1, group, seed, 1000)[sample]
                for p in range(pixels)
            ]
        )
        np.testing.assert_array_equal(got, expected)


def test_sample_limit_comes_from_the_layout():
    assert fk.MAX_SAMPLES == _core.MAX_SAMPLES == (1 << 32) // GROUPS_PER_SAMPLE
    assert 2 + 2 * fk.MAX_BOUNCES < GROUPS_PER_SAMPLE
    scene = lit_sphere_scene({"type": "diffuse"}, "area", 2, 2)
    with pytest.raises(ValueError, match=r"samples must lie in \[1, 2097152\]"):
        fk.render(scene, samples=fk.MAX_SAMPLES + 1)
    with pytest.raises(ValueError, match="sampler must be 'sobol' or 'random'"):
        fk.render(scene, samples=1, sampler="halton")


# ---- convergence and honest variance on a direct-lighting render ---------------------

SPP = (16, 32, 64, 128, 256)
RMSE_SEEDS = range(8)


def _direct_scene(material=None):
    """A 16x16 window of the benchmark scene at 256x256 (sphere edge, shadow and plane under
    the area light), so that a pixel's film dimensions vary little, as in a real render."""
    material = material or {"type": "diffuse", "color": [0.8] * 3}
    scene = sphere_on_plane(material, 256, 256, rings=16, world=0.0)
    scene.film["border"] = [0.45, 0.35, 0.5125, 0.4125]
    return fk.prepare(scene)


def _render(prepared, spp, seed, sampler, bounces=0):
    r = fk.render(prepared, samples=spp, max_bounces=bounces, seed=seed, sampler=sampler)
    x0, y0, x1, y1 = pixel_window(prepared.scene.film)
    crop = (slice(y0, y1), slice(x0, x1))
    return r.combined[crop][..., :3].astype(np.float64), r.variance[crop].astype(np.float64)


@pytest.fixture(scope="module")
def direct():
    prepared = _direct_scene()
    # Converged reference: 2^14 Sobol samples (its RMSE is ~19x below 256 spp's).
    ref = _render(prepared, 1 << 14, 1000, "sobol")[0]
    return prepared, ref


def _rmse_slope(prepared, ref, sampler) -> float:
    rmse = []
    for spp in SPP:
        err = [_render(prepared, spp, seed, sampler)[0] - ref for seed in RMSE_SEEDS]
        rmse.append(np.sqrt(np.mean(np.square(err))) / ref.mean())
    return float(np.polyfit(np.log(SPP), np.log(rmse), 1)[0])


def test_sobol_converges_faster_than_random_on_direct_light(direct):
    prepared, ref = direct
    assert ref.mean() > 0
    sobol, rand = _rmse_slope(prepared, ref, "sobol"), _rmse_slope(prepared, ref, "random")
    assert abs(rand + 0.5) < 0.1, f"random should converge as spp^-0.5, got {rand:.3f}"
    assert sobol <= rand - 0.1, f"RMSE slopes: sobol {sobol:.3f}, random {rand:.3f}"


@pytest.mark.parametrize("case", ["direct light", "glossy, two vertices"])
def test_reported_variance_bounds_the_sobol_error(direct, case):
    """render()'s variance / count is the independent-sample variance of the pixel mean;
    under Sobol the spread of the mean over independent seeds is smaller (the documented
    conservative estimate), and under random it matches; also where a sample's lobe and
    probes are stratified together and the second vertex joins the pattern (Fast Lerp at
    s = 0.8, one bounce)."""
    if case == "direct light":
        prepared, bounces = direct[0], 0
    else:
        prepared = _direct_scene({"type": "lerp", "color": [0.8] * 3, "smoothness": 0.8})
        bounces = 1
    seeds = range(16)
    for sampler, lo, hi in (("sobol", 0.0, 1.0), ("random", 0.8, 1.25)):
        runs = [_render(prepared, 64, 100 + s, sampler, bounces) for s in seeds]
        means = np.stack([m for m, _ in runs])
        spread = means.var(axis=0, ddof=1).sum()
        reported = np.mean([v for _, v in runs], axis=0).sum() / 64  # variance / count
        assert lo < spread / reported < hi, (sampler, spread / reported)
