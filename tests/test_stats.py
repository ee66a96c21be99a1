"""The statistical helpers (tests/stats.py) do what they claim, on synthetic data
with known answers: before any suite trusts them with the kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest
import stats
from scipy import stats as sps

# ---- Sidak -------------------------------------------------------------------


def test_sidak_keeps_the_family_significance():
    assert stats.sidak_alpha(0.01, 1) == pytest.approx(0.01, rel=1e-12)
    for n in (2, 53, 10_000, 10**7):
        a = stats.sidak_alpha(0.01, n)
        assert -math.expm1(n * math.log1p(-a)) == pytest.approx(0.01, rel=1e-12)
        assert 0.01 / n <= a <= 0.01  # between Bonferroni and no correction


@pytest.mark.parametrize(
    ("alpha", "n", "message"),
    [(0.0, 3, "alpha must lie in"), (1.0, 3, "alpha must lie in"), (0.01, 0, "n_tests must be")],
)
def test_sidak_rejects_nonsense(alpha, n, message):
    with pytest.raises(ValueError, match=message):
        stats.sidak_alpha(alpha, n)


# ---- chi-square ----------------------------------------------------------------


def test_chi2_without_pooling_is_pearsons():
    rng = np.random.default_rng(1)
    p = rng.uniform(0.5, 1.5, 40)
    p /= p.sum()
    obs = rng.multinomial(100_000, p)
    res = stats.chi2_test(obs, 100_000 * p)
    ref = sps.chisquare(obs, 100_000 * p)
    assert res.failure is None and res.n_pooled_in == 0
    assert res.dof == 39
    assert res.statistic == pytest.approx(ref.statistic, rel=1e-12)
    assert res.p_value == pytest.approx(ref.pvalue, rel=1e-9)


def test_chi2_pools_sparse_cells_in_increasing_order():
    expected = np.array([1.0, 1.0, 2.0, 2.0, 0.5, 50.0, 60.0, 0.0])
    observed = np.array([0.0, 2.0, 1.0, 3.0, 1.0, 49.0, 60.0, 0.0])
    res = stats.chi2_test(observed, expected)
    # sorted sparse: 0.5, 1, 1, 2, 2 -> pools (0.5+1+1+2 = 4.5, +2 = 6.5) -> one pool
    assert res.n_pooled_in == 5 and res.n_pooled_out == 1
    assert res.dof == 2  # pool + two regular cells - 1 (the empty cell is ignored)
    want = (7.0 - 6.5) ** 2 / 6.5 + (49.0 - 50.0) ** 2 / 50.0 + 0.0
    assert res.statistic == pytest.approx(want)


def test_chi2_fails_outright_on_samples_in_a_zero_probability_cell():
    res = stats.chi2_test([10, 10, 1], [10.5, 10.5, 0.0])
    assert res.failure is not None and "zero expected" in res.failure
    assert res.p_value == 0.0 and not res.passed(1e-300)


def test_chi2_p_values_are_uniform_under_the_null():
    """Calibration, sparse cells included: 400 multinomial draws from the very
    distribution tested give p-values a KS test cannot tell from uniform."""
    rng = np.random.default_rng(2)
    p = np.concatenate([rng.uniform(0.5, 1.5, 60), rng.uniform(0.001, 0.02, 40)])
    p /= p.sum()
    n = 5_000
    pvals = [stats.chi2_test(rng.multinomial(n, p), n * p).p_value for _ in range(400)]
    assert sps.kstest(pvals, "uniform").pvalue > 1e-3


def test_chi2_detects_a_wrong_distribution():
    rng = np.random.default_rng(3)
    p = np.full(50, 1 / 50)
    q = p * (1 + 0.1 * np.sin(np.arange(50)))
    q /= q.sum()
    res = stats.chi2_test(rng.multinomial(200_000, q), 200_000 * p)
    assert res.p_value < 1e-10


def test_chi2_checks_its_inputs():
    with pytest.raises(ValueError, match="differ in shape"):
        stats.chi2_test([1, 2], [1, 2, 3])
    with pytest.raises(ValueError, match="expected counts must be"):
        stats.chi2_test([1, 2], [1, -2])
    with pytest.raises(ValueError, match="observed counts must be"):
        stats.chi2_test([1, np.nan], [1, 2])


# ---- adaptive integration -------------------------------------------------------


@pytest.mark.parametrize("rule", ["lobatto", "gauss"])
def test_integration_is_exact_for_polynomials_of_the_rules_degree(rule):
    order = 5 if rule == "lobatto" else 4  # both exact to degree 7
    f = lambda x, y: x**7 - 3 * x**2 * y**5 + y**3  # noqa: E731
    res = stats.integrate_cells(f, [0.0, 0.5, 2.0], [-1.0, 2.0], rule=rule, order=order)

    def exact(a, b):  # over [a, b] x [-1, 2]
        return 3 * (b**8 - a**8) / 8 - (b**3 - a**3) * 10.5 + (b - a) * 3.75

    assert res.values.shape == (2, 1)
    assert res.values[0, 0] == pytest.approx(exact(0.0, 0.5), rel=1e-12)
    assert res.values[1, 0] == pytest.approx(exact(0.5, 2.0), rel=1e-12)
    assert res.depth_reached == 1 and res.unconverged == 0


def test_gauss_lobatto_nodes_and_weights():
    x, w = stats.gauss_lobatto(5)
    assert x[0] == 0.0 and x[-1] == 1.0 and w.sum() == pytest.approx(1.0, rel=1e-15)
    for k in range(8):
        assert np.sum(w * x**k) == pytest.approx(1.0 / (k + 1), rel=1e-13)


def test_integration_resolves_a_curved_support_edge():
    """A quarter disc (area pi/8 on [0, 1]^2, cut into 4 x 4 cells): the edge of
    the support is refined to max_depth, error ~2^-max_depth of the crossed cells."""
    f = lambda x, y: ((x * x + y * y) < 0.5).astype(float)  # noqa: E731
    e = np.linspace(0.0, 1.0, 5)
    res = stats.integrate_cells(f, e, e, rtol=1e-6, atol=1e-12, max_depth=8)
    assert res.values.sum() == pytest.approx(math.pi / 8, abs=2e-5)
    assert res.boundary > 0 and res.unconverged == 0


def test_lobatto_sees_a_jump_between_the_last_gauss_node_and_the_edge():
    """The failure that the Lobatto rule and support forcing exist for: a jump
    at x = 0.985, past every Gauss-Legendre node of the cell and of its
    quarters, fools coarse-against-fine Gauss (both say 1, they agree)."""
    f = lambda x, y: (x < 0.985).astype(float)  # noqa: E731
    gauss = stats.integrate_cells(f, [0, 1], [0, 1], rule="gauss", order=4, rtol=1e-6)
    lobatto = stats.integrate_cells(f, [0, 1], [0, 1], rtol=1e-6, max_depth=10)
    assert abs(gauss.values.sum() - 0.985) > 0.01  # fooled, silently
    assert lobatto.values.sum() == pytest.approx(0.985, abs=1e-4)


def test_a_sliver_of_support_between_all_nodes_is_found_by_the_probe():
    f = lambda x, y: ((x > 0.62) & (x < 0.63)).astype(float)  # noqa: E731
    res = stats.integrate_cells(f, [0, 1], [0, 1], rtol=1e-6, max_depth=8)
    assert res.probed == 1
    assert res.values.sum() == pytest.approx(0.01, abs=2e-4)
    blind = stats.integrate_cells(f, [0, 1], [0, 1], rtol=1e-6, max_depth=8, probe=0)
    assert blind.values.sum() == 0.0


def test_integration_handles_a_bounded_singular_derivative():
    f = lambda x, y: np.sqrt(x) * (1 + y)  # noqa: E731
    res = stats.integrate_cells(f, np.linspace(0, 1, 3), [0, 1], rtol=1e-9, atol=1e-14)
    err = abs(res.values.sum() - (2 / 3) * 1.5)
    assert err < 1e-6 and res.unconverged > 0  # the x = 0 edge needs more than depth 8
    assert err <= res.error.sum()  # and the error estimate says so honestly


def test_integration_refuses_to_run_away():
    f = lambda x, y: np.sin(1e4 * x * y) ** 2  # noqa: E731
    with pytest.raises(RuntimeError, match="evaluations"):
        stats.integrate_cells(f, [0, 1], [0, 1], rtol=1e-12, max_evaluations=100_000)


def test_integration_rejects_a_non_finite_integrand():
    with pytest.raises(FloatingPointError), np.errstate(divide="ignore"):
        stats.integrate_cells(lambda x, y: 1.0 / (x - x), [0, 1], [0, 1])


# ---- directions on the sphere ---------------------------------------------------


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("axis", [[0, 0, 1], [0, 0, -1], _unit([1, -2, 0.5])])
@pytest.mark.parametrize("power", [1.0, 4.0])
def test_direction_grid_coordinates_round_trip(axis, power):
    grid = stats.DirectionGrid(axis, 10, 20, power=power)
    rng = np.random.default_rng(4)
    xi, phi = rng.uniform(0, 1, 1000), rng.uniform(0, 2 * np.pi, 1000)
    d = grid.directions(xi, phi)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    theta, phi2 = grid.angles(d)
    ok = theta > 1e-6  # the azimuth is undefined at the pole
    assert np.allclose(theta, grid.theta(xi), atol=1e-12)
    assert np.abs(np.angle(np.exp(1j * (phi2 - phi))))[ok].max() < 1e-9
    centres_xi = (np.arange(10) + 0.5) / 10
    centres_phi = (np.arange(20) + 0.5) / 20 * 2 * np.pi
    cx, cp = np.meshgrid(centres_xi, centres_phi, indexing="ij")
    counts = grid.histogram(grid.directions(cx.ravel(), cp.ravel()))
    assert np.array_equal(counts, np.concatenate([np.ones(200), [0.0]]))


def test_direction_grid_integrates_the_cosine_lobe_per_cell():
    """Around +z with power 1 each cell's cosine mass is known in closed form:
    (sin^2 theta1 - sin^2 theta0) dphi / (2 pi) above the horizon, 0 below."""
    grid = stats.DirectionGrid([0, 0, 1], 12, 16, power=1.0)
    res = grid.integrate(lambda d: np.maximum(d[:, 2], 0) / np.pi, rtol=1e-7, atol=1e-12)
    t = np.minimum(grid.theta(grid.xi_edges), np.pi / 2)
    ring = (np.sin(t[1:]) ** 2 - np.sin(t[:-1]) ** 2) / 16
    assert np.allclose(res.values, np.repeat(ring[:, None], 16, axis=1), atol=2e-7)
    assert grid.integrate(lambda d: np.full(len(d), 1 / (4 * np.pi))).values.sum() == (
        pytest.approx(1.0, rel=1e-9)
    )


def test_direction_grid_cap_and_outside_cells():
    grid = stats.DirectionGrid([0, 0, 1], 8, 4, theta_max=1.0, power=4.0, cap_angle=1e-2)
    assert grid.cap_rings() == 2  # outer edges (1/8)^4, (2/8)^4 <= 1e-2 < (3/8)^4
    assert grid.cap_edge == pytest.approx((2 / 8) ** 4, rel=1e-12)
    per_cell = np.arange(grid.n_cells, dtype=float)
    merged = grid.merge_cap(per_cell)
    k = grid.cap_rings() * 4
    assert merged[0] == per_cell[:k].sum() and len(merged) == grid.n_cells - k + 1
    far = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
    assert (grid.cell_index(far) == grid.n_cells - 1).all()
    out = grid.integrate_outside(lambda d: np.full(len(d), 1 / (4 * np.pi)), rtol=1e-9)
    assert out.values.sum() == pytest.approx((1 + math.cos(1.0)) / 2, rel=1e-8)


def test_chi2_directions_accepts_the_truth_and_rejects_a_lie():
    rng = np.random.default_rng(5)
    d = rng.normal(size=(200_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    grid = stats.DirectionGrid(_unit([0.3, 0.2, 1.0]), 12, 24, power=2.0)
    uniform = stats.chi2_directions(grid, d, lambda x: np.full(len(x), 1 / (4 * np.pi)))
    assert uniform.chi2.passed(1e-3) and uniform.integral == pytest.approx(1.0, rel=1e-9)
    # absorb the lower half: directions with z < 0 become a deficit cell
    up = d[:, 2] > 0
    half = stats.chi2_directions(
        grid,
        d[up],
        lambda x: np.where(x[:, 2] > 0, 1 / (4 * np.pi), 0.0),
        deficit_observed=int((~up).sum()),
        integrate_options=dict(rtol=1e-4, max_depth=8),
    )
    assert half.chi2.passed(1e-3), half.summary()
    lie = stats.chi2_directions(grid, d, lambda x: (1 + 0.2 * x[:, 2]) / (4 * np.pi))
    assert lie.chi2.p_value < 1e-10


def test_chi2_directions_requires_the_cap_mass_when_there_is_a_cap():
    grid = stats.DirectionGrid([0, 0, 1], 8, 4, power=4.0, cap_angle=1e-3)
    with pytest.raises(ValueError, match="cap_mass"):
        stats.chi2_directions(grid, np.array([[0, 0, 1.0]]), lambda x: np.ones(len(x)))


# ---- per-pixel Z-test -------------------------------------------------------------


def _render(rng, mean, sigma, n, shape):
    """Per-pixel sample mean and unbiased variance of n normal samples."""
    x = rng.normal(mean, sigma, size=(n, *shape))
    return x.mean(axis=0), x.var(axis=0, ddof=1)


def test_z_test_false_alarm_rate_is_the_significance():
    """Twenty pairs of renders of the same image: each pair is rejected with
    probability 0.01, so more than 3 rejections would be very unlikely (p < 0.002)."""
    rng = np.random.default_rng(6)
    truth = rng.uniform(0, 1, size=(32, 32, 3))
    rejected = 0
    for _ in range(20):
        ma, va = _render(rng, truth, 0.3, 64, truth.shape)
        mb, vb = _render(rng, truth, 0.5, 100, truth.shape)
        rejected += not stats.z_test_images(ma, va, 64, mb, vb, 100, alpha=0.01).passed
    assert rejected <= 3


def test_z_test_p_values_are_uniform_under_the_null():
    rng = np.random.default_rng(7)
    ma, va = _render(rng, 2.0, 1.0, 400, (5000,))
    mb, vb = _render(rng, 2.0, 1.0, 400, (5000,))
    res = stats.z_test_images(ma, va, 400, mb, vb, 400)
    assert sps.kstest(res.p_values, "uniform").pvalue > 1e-3


def test_z_test_finds_the_one_biased_pixel():
    rng = np.random.default_rng(8)
    ma, va = _render(rng, 1.0, 0.2, 256, (16, 16))
    mb, vb = _render(rng, 1.0, 0.2, 256, (16, 16))
    mb[3, 11] += 8 * 0.2 * math.sqrt(2 / 256)  # eight standard errors
    res = stats.z_test_images(ma, va, 256, mb, vb, 256)
    assert not res.passed and res.n_rejected == 1 and res.rejected[3, 11]
    assert "1 of 256 pixels" in res.summary()
    assert res.alpha_per_pixel == pytest.approx(stats.sidak_alpha(0.01, 256))


def test_z_test_zero_variance_pixels():
    m = np.array([0.0, 1.0, 0.5])
    res = stats.z_test_images(m, np.zeros(3), 10, np.array([0.0, 1.0, 0.7]), np.zeros(3), 10)
    assert res.p_values.tolist() == [1.0, 1.0, 0.0]
    # float32 sums of 4096 samples near 0.4 round by ~1e-4 and their variance can cancel
    # to ~0: rounding-sized differences pass, ten times rounding does not
    near = stats.z_test_images([0.39991, 0.399], [0.0, 1e-9], [48, 48], 0.4, 0.0, 4096)
    assert near.p_values[0] > 0.3 and near.p_values[1] < 1e-6


def test_z_test_broadcasts_counts_and_checks_inputs():
    m = np.ones((4, 4, 3))
    counts = np.full((4, 4, 1), 50)
    res = stats.z_test_images(m, m, counts, m, m, 50)
    assert res.p_values.shape == (4, 4, 3) and res.passed
    for bad, message in (
        (dict(var_a=-m), "variances must be non-negative"),
        (dict(n_a=0), "sample counts must be at least 1"),
        (dict(mean_a=m * np.nan), "mean_a must be finite"),
    ):
        args = dict(mean_a=m, var_a=m, n_a=50, mean_b=m, var_b=m, n_b=50)
        args.update(bad)
        with pytest.raises(ValueError, match=message):
            stats.z_test_images(**args)
