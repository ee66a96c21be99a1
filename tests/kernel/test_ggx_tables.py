"""The GGX albedo tables of ggx_tables.h are what cpp_kernel/tools/ggx_tables.py defines
(entries recomputed here) and agree with Cycles' own (the sums of its shader.tables)."""

import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "cpp_kernel", "tools"))
import ggx_tables  # noqa: E402

# Sums of Cycles 4.x-5.x's table_ggx_E, table_ggx_Eavg and table_ggx_gen_schlick_ior_s
# (intern/cycles/scene/shader.tables, Monte Carlo with 2^23, 2^26 and 2^20 samples).
CYCLES_SUMS = {"ggx_E": 849.736018, "ggx_Eavg": 25.879163, "ggx_gen_schlick_ior_s": 184.247126}


@pytest.fixture(scope="module")
def tables():
    return ggx_tables.read_header()


def test_the_tables_have_cycles_sizes_and_stay_in_0_1(tables):
    assert {k: v.size for k, v in tables.items()} == {
        "ggx_E": 1024,
        "ggx_Eavg": 32,
        "ggx_gen_schlick_ior_s": 4096,
    }
    for values in tables.values():
        assert np.all((values >= 0.0) & (values <= 1.0))


@pytest.mark.parametrize("name", CYCLES_SUMS)
def test_the_tables_agree_with_cycles_within_1e4_an_entry(tables, name):
    per_entry = abs(tables[name].sum() - CYCLES_SUMS[name]) / tables[name].size
    assert per_entry < 1e-4, (name, tables[name].sum(), CYCLES_SUMS[name])


def test_entries_are_the_generators_integrals(tables):
    n_e, n_s = ggx_tables.N_E, ggx_tables.N_S
    rng = np.random.default_rng(5)
    for _ in range(4):
        i, j = rng.integers(n_e, size=2)
        want = ggx_tables.table_e(ggx_tables.axis(n_e)[i], ggx_tables.axis(n_e)[j])
        assert tables["ggx_E"][j * n_e + i] == pytest.approx(want, abs=2e-6)
        a, b, c = rng.integers(n_s, size=3)
        want = ggx_tables.table_s(
            ggx_tables.axis(n_s)[a], ggx_tables.axis(n_s)[b], ggx_tables.axis(n_s, 0.99)[c]
        )
        got = tables["ggx_gen_schlick_ior_s"][(c * n_s + b) * n_s + a]
        assert got == pytest.approx(want, abs=2e-6)
    i = rng.integers(n_e)
    want = ggx_tables.table_eavg(ggx_tables.axis(n_e)[i])
    assert tables["ggx_Eavg"][i] == pytest.approx(want, abs=2e-6)


@pytest.mark.parametrize("rough,mu", [(1.0, 1.0), (0.7, 0.3), (0.4, 0.05)])
def test_e_is_the_mean_sample_weight_of_the_kernels_ggx(rough, mu):
    # The table is the directional albedo of the lobe the kernel samples: the mean of
    # bsdf_ggx_sample's weights, within 4 standard errors.
    from fastlerp_kernel import sampling

    wo = [np.sqrt(1.0 - mu * mu), 0.0, mu]
    _, _, w, _ = sampling.sample_records(sampling.LOBE_GGX, wo, rough * rough, 400_000, 9)
    err = 4.0 * w.std() / np.sqrt(w.size)
    assert abs(w.mean() - ggx_tables.table_e(rough, mu)) < err, (w.mean(), err)


def test_eavg_at_roughness_1_is_cycles(tables):
    assert tables["ggx_Eavg"][-1] == pytest.approx(0.40914, abs=2e-4)  # Cycles' table
    assert tables["ggx_E"][ggx_tables.N_E * (ggx_tables.N_E - 1)] == 1.0  # mu = 1, mirror
