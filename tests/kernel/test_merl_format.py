"""The MERL reader and writer (fastlerp_kernel.merl): the reader agrees with an independent
lookup written here from the format's definition (MERL's BRDFRead.cpp, transcribed) at
random direction pairs, a written table reads back bit-exactly, trilinear interpolation
recovers a tabulated analytic BRDF, and bad files (truncated, foreign dimensions, NaN,
nothing measured) raise a ValueError naming the problem and the file."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from fastlerp_kernel import merl

RNG_SEED = 15


def _rotate(v, axis, angle):
    """Rodrigues' rotation, as MERL's rotate_vector."""
    axis = np.asarray(axis, float)
    c, s = math.cos(angle), math.sin(angle)
    return v * c + axis * np.dot(v, axis) * (1 - c) + np.cross(axis, v) * s


def merl_lookup(raw: np.ndarray, wi, wo):
    """MERL's lookup_brdf_val on the raw file values (3 * 90 * 90 * 180), one pair at a
    time from spherical angles, light direction ``wi`` ("in") and view ``wo``."""
    theta_in, fi_in = math.acos(wi[2]), math.atan2(wi[1], wi[0])
    theta_out, fi_out = math.acos(wo[2]), math.atan2(wo[1], wo[0])
    vin = np.array(
        [
            math.sin(theta_in) * math.cos(fi_in),
            math.sin(theta_in) * math.sin(fi_in),
            math.cos(theta_in),
        ]
    )
    vout = np.array(
        [
            math.sin(theta_out) * math.cos(fi_out),
            math.sin(theta_out) * math.sin(fi_out),
            math.cos(theta_out),
        ]
    )
    half = (vin + vout) / np.linalg.norm(vin + vout)
    theta_half = math.acos(half[2])
    fi_half = math.atan2(half[1], half[0])
    temp = _rotate(vin, [0, 0, 1], -fi_half)
    diff = _rotate(temp, [0, 1, 0], -theta_half)
    theta_diff = math.acos(max(-1.0, min(1.0, diff[2])))
    fi_diff = math.atan2(diff[1], diff[0])

    if theta_half <= 0.0:
        ih = 0
    else:
        ih = min(max(int(math.sqrt(theta_half / (math.pi / 2) * 90 * 90)), 0), 89)
    idd = min(max(int(theta_diff / (math.pi * 0.5) * 90), 0), 89)
    if fi_diff < 0.0:
        fi_diff += math.pi
    ip = min(max(int(fi_diff / math.pi * 360 / 2), 0), 179)
    ind = ip + idd * 180 + ih * 180 * 90
    n = 90 * 90 * 180
    return np.array(
        [
            raw[ind] * (1.0 / 1500.0),
            raw[ind + n] * (1.15 / 1500.0),
            raw[ind + 2 * n] * (1.66 / 1500.0),
        ]
    )


def upper_directions(rng, n):
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2])
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def random_file(tmp_path_factory):
    """A MERL file of random raw values (a few missing), written byte by byte here."""
    rng = np.random.default_rng(RNG_SEED)
    raw = rng.uniform(0.0, 3000.0, 3 * 90 * 90 * 180)
    raw[rng.random(raw.size) < 0.01] = -1.0
    path = tmp_path_factory.mktemp("merl") / "random.binary"
    path.write_bytes(np.array([90, 90, 180], "<i4").tobytes() + raw.astype("<f8").tobytes())
    return path, raw


def test_reader_agrees_with_merl_lookup_at_random_pairs(random_file):
    path, raw = random_file
    brdf = merl.read(path)
    assert brdf.table.shape == (3, 90, 90, 180) and brdf.table.dtype == np.float64
    rng = np.random.default_rng(RNG_SEED + 1)
    wo, wi = upper_directions(rng, 2000), upper_directions(rng, 2000)
    got = brdf.eval(wo, wi, interpolation="nearest")
    want = np.array([np.maximum(merl_lookup(raw, i, o), 0.0) for o, i in zip(wo, wi, strict=True)])
    # a pair within rounding of a cell boundary may fall on either side in the two codes
    same = np.all(got == want, axis=1)
    assert same.mean() >= 0.999, f"{(~same).sum()} of {len(same)} pairs disagree"


def test_reader_is_reciprocal_and_zero_below_horizon(random_file):
    brdf = merl.read(random_file[0])
    rng = np.random.default_rng(RNG_SEED + 2)
    wo, wi = upper_directions(rng, 2000), upper_directions(rng, 2000)
    a, b = brdf.eval(wo, wi, "nearest"), brdf.eval(wi, wo, "nearest")
    assert np.mean(np.all(a == b, axis=1)) > 0.995
    below = wi * [1, 1, -1]
    assert np.all(brdf.eval(wo, below) == 0) and np.all(brdf.eval(below, wo) == 0)


def test_written_table_reads_back_bit_exactly(tmp_path):
    table = merl.tabulate(merl.plastic())
    merl.write(tmp_path / "plastic.binary", table)
    back = merl.read(tmp_path / "plastic.binary").table
    assert back.tobytes() == table.tobytes()
    assert (tmp_path / "plastic.binary").stat().st_size == merl.FILE_BYTES == 34_992_012


def test_file_read_written_and_read_again_is_unchanged(random_file, tmp_path):
    table = merl.read(random_file[0]).table
    merl.write(tmp_path / "again.binary", table)
    assert merl.read(tmp_path / "again.binary").table.tobytes() == table.tobytes()


@pytest.mark.parametrize(
    "name, fn",
    [
        ("ggx 0.3", merl.ggx(0.3, f0=(0.9, 0.6, 0.5))),
        ("oren-nayar", merl.oren_nayar(0.5)),
        ("plastic", merl.plastic()),
    ],
)
def test_linear_lookup_recovers_the_tabulated_brdf(name, fn):
    """Trilinear interpolation over MERL's cells: at 10^4 random pairs away from grazing
    angles (both cosines above 0.1) the median relative error is under 1% and the 95th
    percentile under 5%; nearest (MERL's own lookup) is worse."""
    brdf = merl.make(fn)
    rng = np.random.default_rng(RNG_SEED + 3)
    wo, wi = upper_directions(rng, 40000), upper_directions(rng, 40000)
    keep = (wo[:, 2] > 0.1) & (wi[:, 2] > 0.1)
    wo, wi = wo[keep][:10000], wi[keep][:10000]
    want = fn(wo, wi)
    scale = np.maximum(want, 1e-3 * want.max())
    lin = np.abs(brdf.eval(wo, wi) - want) / scale
    near = np.abs(brdf.eval(wo, wi, "nearest") - want) / scale
    assert np.median(lin) < 0.01 and np.percentile(lin, 95) < 0.05, name
    assert np.median(lin) < np.median(near), name


def test_cells_hold_the_brdf_at_their_integer_indices():
    """tabulate samples f at (theta_h, theta_d, phi_d) = ((i/90)^2 90, j, k) degrees and the
    continuous indices of those directions are the cell's own."""
    wo, wi = merl.cell_directions()
    sel = np.random.default_rng(RNG_SEED + 4).choice(len(wo), 5000, replace=False)
    sel = sel[wo[sel, 2] > 1e-3]
    i, j, k = merl.continuous_indices(*merl.half_diff(wo[sel], wi[sel]))
    ii, jj, kk = np.unravel_index(sel, (90, 90, 180))
    assert np.allclose(i, ii, atol=1e-6) and np.allclose(j, jj, atol=1e-6)
    k_err = np.abs((k - kk + 90) % 180 - 90)  # phi_d wraps with period pi
    assert np.all(k_err[jj > 0] < 1e-5)  # phi_d is undefined at theta_d = 0
    table = merl.tabulate(merl.lambert((0.2, 0.4, 0.6)))
    valid = table[0] >= 0
    assert np.allclose(table[:, valid], (np.array([0.2, 0.4, 0.6]) / np.pi)[:, None])
    assert not valid.all() and valid.any()  # grazing cells whose wo is below are missing


def _write(path, dims=(90, 90, 180), values=None, cut=0):
    values = np.ones(3 * 90 * 90 * 180) if values is None else values
    data = np.array(dims, "<i4").tobytes() + values.astype("<f8").tobytes()
    path.write_bytes(data[: len(data) - cut])
    return path


def test_bad_files_name_the_problem_and_the_file(tmp_path):
    with pytest.raises(ValueError, match=r"short\.binary.*truncated: 34991012 bytes"):
        merl.read(_write(tmp_path / "short.binary", cut=1000))
    with pytest.raises(ValueError, match=r"tiny\.binary.*truncated: 5 bytes"):
        (tmp_path / "tiny.binary").write_bytes(b"12345")
        merl.read(tmp_path / "tiny.binary")
    with pytest.raises(ValueError, match=r"dims\.binary.*dimensions \(90, 90, 360\)"):
        merl.read(_write(tmp_path / "dims.binary", dims=(90, 90, 360)))
    values = np.ones(3 * 90 * 90 * 180)
    values[90 * 90 * 180 + 7] = np.nan
    with pytest.raises(ValueError, match=r"nan\.binary.*1 NaN or infinite.*G at theta_half 0, "):
        merl.read(_write(tmp_path / "nan.binary", values=values))
    values = np.ones(3 * 90 * 90 * 180)
    values[2 * 90 * 90 * 180 :] = -1.0
    with pytest.raises(ValueError, match=r"blue\.binary.*blue channel has no measured value"):
        merl.read(_write(tmp_path / "blue.binary", values=values))
    with pytest.raises(ValueError, match=r"negative\.binary.*red channel has no measured"):
        merl.read(_write(tmp_path / "negative.binary", values=-np.ones(3 * 90 * 90 * 180)))
    with pytest.raises(ValueError, match=r"long\.binary.*too long"):
        path = _write(tmp_path / "long.binary")
        path.write_bytes(path.read_bytes() + b"\0" * 8)
        merl.read(path)
    with pytest.raises(ValueError, match=r"is not a regular file"):
        merl.read(tmp_path)
    with pytest.raises(ValueError, match=r"missing\.binary.*cannot be read"):
        merl.read(tmp_path / "missing.binary")


def test_write_refuses_a_bad_table(tmp_path):
    with pytest.raises(ValueError, match=r"table must be a \(3, 90, 90, 180\) array"):
        merl.write(tmp_path / "x.binary", np.zeros((3, 90, 90, 360)))
    bad = np.zeros(merl.SHAPE)
    bad[0, 0, 0, 0] = np.inf
    with pytest.raises(ValueError, match="table holds NaN or infinite"):
        merl.write(tmp_path / "x.binary", bad)
    assert not (tmp_path / "x.binary").exists()


def test_a_path_is_read_once_until_the_file_changes(tmp_path):
    path = tmp_path / "lambert.binary"
    merl.write(path, merl.tabulate(merl.lambert((0.5, 0.5, 0.5))))
    first = merl.as_brdf("brdf", str(path))
    assert merl.as_brdf("brdf", path) is first
    merl.write(path, merl.tabulate(merl.lambert((0.25, 0.25, 0.25))))
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    second = merl.as_brdf("brdf", path)
    assert second is not first and second.table.max() < first.table.max()
