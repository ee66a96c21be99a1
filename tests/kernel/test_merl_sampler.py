"""The measured material's sampler (measured.h) draws from its closed-form density, and
that density is a density of the table's own f cos: for three tabulated BRDFs (GGX with
Schlick's Fresnel, a two-lobe plastic, a near mirror) at incidences 0, 30, 60 and 85
degrees, (1) chi-square of the half vectors of 10^6 samples over the tables' cells, each
split into 2 x 2 equal solid angles and both mirror sides, against the cell
probabilities read here from the block's CDFs (measured.h's layout); (2) measured_pdf
equals P / (2 Omega) / (4 wo.h) written here from those CDFs; (3) the pdf integrates to
1 less the absorbed samples' share; (4) the mean weight f_avg cos / pdf is the albedo
of the float64 table (merl.MerlBRDF.eval) by quadrature, so the pdf, its Jacobian and
the lookup agree."""

from __future__ import annotations

import math

import fastlerp_kernel as fk
import numpy as np
import pytest
import stats
from fastlerp_kernel import _core, merl
from fastlerp_kernel.sampling import measured_eval, measured_pdf, sample_measured

from . import cases

N_H, N_PHI, N_O = 90, 64, 32  # measured.h FL_MEASURED_THETA_H, _PHI_H_BINS, _THETA_O_BINS
SAMPLING = 3 * 90 * 90 * 180
BIN = N_H * (1 + N_PHI)
SAMPLES = 1_000_000
INCIDENCES = (0.0, 30.0, 60.0, 85.0)
BRDFS = {
    "ggx-schlick": lambda: merl.ggx(0.2, f0=(0.9, 0.6, 0.3)),
    "plastic": lambda: merl.plastic((0.6, 0.2, 0.1), alpha=0.05),
    "near-mirror": lambda: merl.near_mirror(0.02),
}
N_TESTS = 2 * len(BRDFS) * len(INCIDENCES)  # chi-square and the pdf-integral z-test
ALPHA = stats.sidak_alpha(cases.FAMILY_SIGNIFICANCE, N_TESTS)
CASES = [(b, t) for b in BRDFS for t in INCIDENCES]
IDS = [f"{b}-theta={t:g}" for b, t in CASES]


@pytest.fixture(scope="module")
def brdfs():
    return {name: merl.make(make()) for name, make in BRDFS.items()}


def edge_omc(k):
    """1 - cos of MERL's theta_h edge (k / 90)^2 pi/2."""
    return 1.0 - np.cos((np.asarray(k, float) / N_H) ** 2 * (np.pi / 2))


def bins(wo):
    """The two incidence bins of wo and the second's weight (measured.h's rule)."""
    x = math.atan2(math.hypot(wo[0], wo[1]), wo[2]) / math.radians(89.0) * (N_O - 1)
    x = min(max(x, 0.0), N_O - 1)
    b0 = min(int(x), N_O - 2)
    return b0, min(max(x - b0, 0.0), 1.0)


def cell_probabilities(block, wo):
    """P(k, m) (90, 64) of the incidence mixture, from the block's CDFs."""
    b0, w1 = bins(wo)
    out = np.zeros((N_H, N_PHI))
    for b, w in ((b0, 1 - w1), (b0 + 1, w1)):
        at = SAMPLING + b * BIN
        marginal = np.diff(np.concatenate([[0.0], block[at : at + N_H].astype(np.float64)]))
        rows = block[at + N_H : at + BIN].astype(np.float64).reshape(N_H, N_PHI)
        cond = np.diff(np.concatenate([np.zeros((N_H, 1)), rows], axis=1), axis=1)
        out += w * marginal[:, None] * cond
    return out


def half_vector_cells(wo, wi):
    """(k, m, side, quarter in omc, quarter in phi) of h = normalize(wo + wi), in wo's
    azimuthal frame, and h.z, (wo.h)."""
    wo = np.asarray(wo, np.float64)
    h = wo + wi.astype(np.float64)
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    h[h[:, 2] < 0] *= -1  # an absorbed sample with wo.h < 0 reflected through -h
    so = math.hypot(wo[0], wo[1])
    cx, sy = (wo[0] / so, wo[1] / so) if so > 0 else (1.0, 0.0)
    hx, hy = h[:, 0] * cx + h[:, 1] * sy, h[:, 1] * cx - h[:, 0] * sy
    theta_h = np.arctan2(np.hypot(hx, hy), h[:, 2])
    k = np.minimum((np.sqrt(theta_h / (np.pi / 2)) * N_H).astype(int), N_H - 1)
    phi = np.arctan2(np.abs(hy), hx)
    m = np.minimum((phi / np.pi * N_PHI).astype(int), N_PHI - 1)
    omc = 2 * np.sin(theta_h / 2) ** 2
    q_omc = omc >= 0.5 * (edge_omc(k) + edge_omc(k + 1))
    q_phi = phi >= (m + 0.5) * np.pi / N_PHI
    return k, m, hy < 0, q_omc, q_phi, h @ wo


@pytest.mark.parametrize(("name", "incidence"), CASES, ids=IDS)
def test_samples_fill_the_tables_cells(brdfs, name, incidence):
    brdf = brdfs[name]
    wo = cases.kernel_wo(incidence)
    dirs, pdf, weight, flags = sample_measured(
        brdf, wo, SAMPLES, cases.case_seed(15, len(name), incidence)
    )
    k, m, side, qa, qb, _ = half_vector_cells(wo, dirs)
    flat = (((k * N_PHI + m) * 2 + side) * 2 + qa) * 2 + qb
    observed = np.bincount(flat, minlength=N_H * N_PHI * 8)
    expected = np.repeat(cell_probabilities(brdf.block(), wo).ravel() / 8, 8) * SAMPLES
    res = stats.chi2_test(observed, expected)
    assert res.passed(ALPHA), f"{name} at {incidence} deg: " + res.summary()
    absorbed = flags == 0
    assert np.all(weight[absorbed] == 0) and np.all(weight[~absorbed] > 0)


def test_the_cell_test_sees_a_sampler_that_ignores_the_incidence_mixture(brdfs):
    """Power: at 85 degrees the samples against bin b0's cells alone fail."""
    brdf = brdfs["plastic"]
    wo = cases.kernel_wo(85.0)
    dirs = sample_measured(brdf, wo, SAMPLES, 7)[0]
    k, m, side, qa, qb, _ = half_vector_cells(wo, dirs)
    flat = (((k * N_PHI + m) * 2 + side) * 2 + qa) * 2 + qb
    b0, _ = bins(wo)
    wrong = cell_probabilities(brdf.block(), cases.kernel_wo(b0 / (N_O - 1) * 89.0))
    res = stats.chi2_test(
        np.bincount(flat, minlength=wrong.size * 8), np.repeat(wrong.ravel() / 8, 8) * SAMPLES
    )
    assert not res.passed(ALPHA), res.summary()


@pytest.mark.parametrize("incidence", INCIDENCES)
def test_pdf_is_the_cell_probability_over_its_solid_angle(brdfs, incidence):
    brdf = brdfs["ggx-schlick"]
    wo = cases.kernel_wo(incidence, azimuth_deg=40.0)
    rng = np.random.default_rng(15)
    wi = rng.normal(size=(20000, 3))
    wi[:, 2] = np.abs(wi[:, 2])
    wi = (wi / np.linalg.norm(wi, axis=1, keepdims=True)).astype(np.float32)
    k, m, _, _, _, oh = half_vector_cells(wo, wi)
    omega = (edge_omc(k + 1) - edge_omc(k)) * 2 * np.pi / N_PHI
    want = cell_probabilities(brdf.block(), wo)[k, m] / omega / (4 * oh)
    got = measured_pdf(brdf, wo, wi)
    near_edge = np.abs(got - want) > 1e-3 * want  # h within float32 rounding of a cell edge
    assert near_edge.mean() < 1e-3
    assert np.allclose(got[~near_edge], want[~near_edge], rtol=1e-3)
    assert np.all(measured_pdf(brdf, wo, wi * np.float32([1, 1, -1])) == 0)


def hemisphere_quadrature(wo, n_theta=360, n_phi=256):
    """Nodes wi (n, 3) and weights (solid angle) of a quadrature over the half vector on
    the upper side, fine near h = n (theta_h = (pi/2) x^2, x in midpoints), mapped to wi:
    dwi = 4 (wo.h) dh; returns (wi, weight, valid)."""
    x = (np.arange(n_theta) + 0.5) / n_theta
    th = (np.pi / 2) * x * x
    dth = np.pi * x / n_theta
    ph = (np.arange(n_phi) + 0.5) / n_phi * 2 * np.pi
    th, ph = np.meshgrid(th, ph, indexing="ij")
    dh = (np.sin(th) * dth[:, None] * (2 * np.pi / n_phi)).ravel()
    h = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    oh = h @ wo
    wi = 2 * oh[:, None] * h - wo
    valid = (oh > 0) & (wi[:, 2] > 0)
    return wi, dh * 4 * np.maximum(oh, 0), valid


@pytest.mark.parametrize(("name", "incidence"), CASES, ids=IDS)
def test_pdf_integrates_to_one_less_the_absorbed_share(brdfs, name, incidence):
    brdf = brdfs[name]
    wo = cases.kernel_wo(incidence)
    wi, w, valid = hemisphere_quadrature(wo)
    integral = float(np.sum(measured_pdf(brdf, wo, wi[valid].astype(np.float32)) * w[valid]))
    flags = sample_measured(brdf, wo, SAMPLES, cases.case_seed(16, len(name), incidence))[3]
    p_absorbed = float(np.mean(flags == 0))
    sd = math.sqrt(max(p_absorbed * (1 - p_absorbed), 1.0 / SAMPLES) / SAMPLES)
    quad_err = 1e-3  # the quadrature of a piecewise-constant density (its cells' edges)
    z = (integral + p_absorbed - 1.0) / math.hypot(sd, quad_err)
    assert abs(z) < stats_z(ALPHA), f"{name}: integral {integral:.5f} + absorbed {p_absorbed:.5f}"


def stats_z(alpha: float) -> float:
    from scipy.stats import norm

    return float(norm.isf(alpha / 2))


@pytest.mark.parametrize(("name", "incidence"), CASES, ids=IDS)
def test_mean_weight_is_the_albedo_of_the_table(brdfs, name, incidence):
    brdf = brdfs[name]
    wo = cases.kernel_wo(incidence)
    wi, w, valid = hemisphere_quadrature(wo)
    f = brdf.eval(np.broadcast_to(wo, wi[valid].shape), wi[valid])
    albedo = float(np.sum(f.mean(axis=1) * wi[valid, 2] * w[valid]))
    weight = sample_measured(brdf, wo, SAMPLES, cases.case_seed(17, len(name), incidence))[2]
    mean, sd = float(weight.mean()), float(weight.std() / math.sqrt(SAMPLES))
    # 4 sigma of the mean beside the quadrature's and the float32 lookup's 0.1%
    assert abs(mean - albedo) < 4 * sd + 1e-3 * albedo, f"{name}: {mean:.5f} vs {albedo:.5f}"


def test_kernel_lookup_is_the_float64_reference(brdfs):
    """measured_eval (float32, the kernel's) is MerlBRDF.eval's "linear" within float32
    rounding of the indices, missing cells and the horizon included."""
    rng = np.random.default_rng(16)
    for name, brdf in brdfs.items():
        wo, wi = rng.normal(size=(2, 5000, 3))
        wo[:, 2], wi[:, 2] = np.abs(wo[:, 2]), np.abs(wi[:, 2])
        wo /= np.linalg.norm(wo, axis=1, keepdims=True)
        wi /= np.linalg.norm(wi, axis=1, keepdims=True)
        got = np.array(
            [
                measured_eval(brdf, o, i[None].astype(np.float32))[0]
                for o, i in zip(wo[:200], wi[:200], strict=True)
            ]
        )
        want = brdf.eval(wo[:200], wi[:200])
        assert np.allclose(got, want, rtol=2e-3, atol=1e-6 * want.max()), name


def test_sampling_tables_are_small_beside_the_table():
    table, sampling = merl.MerlBRDF(np.zeros(merl.SHAPE)).kernel_bytes
    assert table == 3 * 90 * 90 * 180 * 4 and sampling == N_O * BIN * 4
    assert _core.MEASURED_FLOATS * 4 == table + sampling
    assert sampling < 0.05 * merl.FILE_BYTES
    assert fk.sampling.measured_pdf is measured_pdf
