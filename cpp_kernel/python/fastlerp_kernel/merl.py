"""Measured BRDFs in the MERL binary format (Matusik et al. 2003), read, written and made.

The format: three little-endian int32 dimensions 90, 90, 180, then three blocks (red,
green, blue) of 90 * 90 * 180 float64 values indexed (theta_half, theta_diff, phi_diff),
phi_diff fastest. In the half/difference coordinates of Rusinkiewicz (1998), with the
half vector h = normalize(wo + wi) at polar angle theta_h and azimuth phi_h, and the
difference vector d = wi rotated by -phi_h about z, then by -theta_h about y (polar
angle theta_d, azimuth phi_d), a cell's indices are MERL's (BRDFRead.cpp)

    i = sqrt(theta_h / (pi / 2)) * 90,  j = theta_d / (pi / 2) * 90,  k = phi_d / pi * 180,

with phi_d folded into [0, pi) by reciprocity (the BRDF is unchanged under
phi_d -> phi_d + pi). A file's value times the channel's scale (1/1500, 1.15/1500,
1.66/1500) is the BRDF f in 1/sr; a negative value means "not measured".

The API (directions in the sampler API's local frame, normal +z, both pointing away
from the surface; arrays of shape (n, 3)):

- ``read(path) -> MerlBRDF``: the file, checked (size, dimensions, NaN or infinite
  values, a channel without any measured value: ``ValueError`` naming the problem and
  the file).
- ``MerlBRDF.table``: the scaled float64 table (3, 90, 90, 180), negative = missing;
  ``MerlBRDF.eval(wo, wi, interpolation="linear")``: f (n, 3) in RGB, 0 where either
  direction is below the horizon. "linear" interpolates the table trilinearly in the
  continuous indices (i, j, k) above (cell (i, j, k) holds f at the integer indices,
  which is where ``tabulate`` evaluates it; phi_d wraps with period pi, theta_h and
  theta_d clamp at their last cell) over the measured corners only, their weights
  renormalised; "nearest" is MERL's own lookup (indices truncated). The kernel's
  ``measured`` material uses "linear" (cpp_kernel/include/fastlerp/measured.h).
- ``write(path, table)``: a scaled table (3, 90, 90, 180) to a MERL file; a table that
  came from ``read`` or ``tabulate`` reads back bit-exactly (``tabulate`` rounds its
  values to those a file can hold).
- ``tabulate(fn) -> table``: fn(wo, wi) -> f (n, 3) sampled at every cell's integer
  indices (phi_h = 0), cells whose wo lies below the horizon marked missing (-1).
- Analytic BRDFs for tests and benchmarks, each ``fn(wo, wi) -> f (n, 3)``: ``ggx``
  (the kernel's GGX material, optionally with Schlick or dielectric Fresnel),
  ``lambert``, ``oren_nayar``, ``plastic`` (a diffuse base under a dielectric GGX
  coat) and ``near_mirror``.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ._checks import choice, real, rgb

N_THETA_H, N_THETA_D, N_PHI_D = 90, 90, 180
SHAPE = (3, N_THETA_H, N_THETA_D, N_PHI_D)
CELLS = N_THETA_H * N_THETA_D * N_PHI_D
SCALES = (1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0)
HEADER_BYTES = 12
FILE_BYTES = HEADER_BYTES + 3 * CELLS * 8  # 34,992,012: the 33.4 MiB of the paper
INTERPOLATIONS = ("linear", "nearest")

_SCALE = np.array(SCALES).reshape(3, 1, 1, 1)


@dataclass(frozen=True, eq=False)
class MerlBRDF:
    """A measured BRDF: the scaled table (3, 90, 90, 180) float64, negative = missing,
    and the file it came from (None for a table made in memory)."""

    table: np.ndarray
    path: str | None = None
    _block: list = field(default_factory=list, repr=False)  # the kernel's block, once built

    def __repr__(self) -> str:
        return f"MerlBRDF(path={self.path!r})"

    def block(self) -> np.ndarray:
        """The kernel's block (measured.h): the float32 table and its sampling tables,
        built once (in C++, ~0.1 s)."""
        if not self._block:
            from . import _core

            table = np.ascontiguousarray(check_table("MerlBRDF.table", self.table))
            self._block.append(_core.measured_block(table))
        return self._block[0]

    def eval(self, wo, wi, interpolation: str = "linear") -> np.ndarray:
        """f(wo, wi) (n, 3) RGB in 1/sr; 0 where wo or wi lies below the horizon."""
        return evaluate(self.table, wo, wi, interpolation)

    @property
    def nbytes(self) -> int:
        """Bytes of the MERL file that holds this table."""
        return FILE_BYTES

    @property
    def kernel_bytes(self) -> tuple[int, int]:
        """Bytes the kernel holds for it: (the float32 table, its sampling tables)."""
        from . import _core

        table = int(_core.MEASURED_SAMPLING) * 4
        return table, int(_core.MEASURED_FLOATS) * 4 - table


@functools.lru_cache(maxsize=16)
def _read_cached(path: str, mtime_ns: int, size: int) -> MerlBRDF:
    return read(path)


def as_brdf(name: str, value) -> MerlBRDF:
    """A MerlBRDF, or the MERL file at a path read (ValueError names ``name``); the last
    16 files read this way are kept (by path, size and modification time), so that a
    scene exported again does not read and build its tables again."""
    if isinstance(value, MerlBRDF):
        return value
    if isinstance(value, (str, os.PathLike)):
        try:
            path = os.path.abspath(os.fspath(value))
            if not os.path.isfile(path):
                return read(path)  # the error that names what is wrong
            st = os.stat(path)
            return _read_cached(path, st.st_mtime_ns, st.st_size)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    raise ValueError(
        f"{name} must be a fastlerp_kernel.merl.MerlBRDF or a MERL file's path, "
        f"got {type(value).__name__}"
    )


def _fail(path, problem: str):
    raise ValueError(f"MERL file {os.fspath(path)!r}: {problem}")


def read(path) -> MerlBRDF:
    """The checked, scaled table of the MERL file at ``path``."""
    if os.path.exists(path) and not os.path.isfile(path):
        _fail(path, "is not a regular file")
    try:
        with open(path, "rb") as f:
            data = f.read(FILE_BYTES + 1)
    except OSError as exc:
        _fail(path, f"cannot be read ({exc.strerror or exc})")
    if len(data) < HEADER_BYTES:
        _fail(path, f"is truncated: {len(data)} bytes, not even the 12-byte header")
    dims = np.frombuffer(data, "<i4", 3)
    if tuple(dims) != (N_THETA_H, N_THETA_D, N_PHI_D):
        _fail(path, f"has dimensions {tuple(int(d) for d in dims)}, not (90, 90, 180)")
    if len(data) != FILE_BYTES:
        what = "is truncated" if len(data) < FILE_BYTES else "is too long"
        size = f"{len(data)}" if len(data) <= FILE_BYTES else f"more than {FILE_BYTES}"
        _fail(path, f"{what}: {size} bytes where 90 x 90 x 180 needs {FILE_BYTES}")
    raw = np.frombuffer(data, "<f8", 3 * CELLS, HEADER_BYTES).reshape(SHAPE)
    bad = ~np.isfinite(raw)
    if bad.any():
        c, i, j, k = np.argwhere(bad)[0]
        _fail(
            path,
            f"holds {int(bad.sum())} NaN or infinite values (the first: "
            f"{'RGB'[c]} at theta_half {i}, theta_diff {j}, phi_diff {k})",
        )
    for c in range(3):
        if not (raw[c] >= 0).any():
            _fail(path, f"the {'red green blue'.split()[c]} channel has no measured value")
    return MerlBRDF(raw * _SCALE, os.fspath(path))


def check_table(name: str, table) -> np.ndarray:
    """A scaled table (3, 90, 90, 180) of finite float64 values with something measured."""
    arr = np.asarray(table)
    if arr.shape != SHAPE or arr.dtype.kind not in "fiu":
        raise ValueError(f"{name} must be a (3, 90, 90, 180) array of numbers, got {arr.shape}")
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} holds NaN or infinite values")
    if not all((arr[c] >= 0).any() for c in range(3)):
        raise ValueError(f"{name}: a channel has no measured (non-negative) value")
    return arr


def write(path, table) -> None:
    """Write a scaled table (3, 90, 90, 180) as a MERL file."""
    arr = check_table("table", table)
    raw = arr / _SCALE
    # raw * scale may round to a neighbour of the value: take raw's neighbour instead
    for step in (np.inf, -np.inf):
        off = raw * _SCALE != arr
        raw[off] = np.where(
            np.nextafter(raw, step)[off] * np.broadcast_to(_SCALE, SHAPE)[off] == arr[off],
            np.nextafter(raw, step)[off],
            raw[off],
        )
    with open(path, "wb") as f:
        f.write(np.array([N_THETA_H, N_THETA_D, N_PHI_D], "<i4").tobytes())
        f.write(np.ascontiguousarray(raw, "<f8").tobytes())


# ---- the coordinates ----------------------------------------------------------------


def half_diff(wo: np.ndarray, wi: np.ndarray):
    """(theta_h, theta_d, phi_d) of unit direction pairs, phi_d in [0, pi)."""
    h = wo + wi
    h = h / np.linalg.norm(h, axis=-1, keepdims=True)
    theta_h = np.arccos(np.clip(h[:, 2], -1.0, 1.0))
    phi_h = np.arctan2(h[:, 1], h[:, 0])
    ct, st, cp, sp = np.cos(theta_h), np.sin(theta_h), np.cos(phi_h), np.sin(phi_h)
    # d = Ry(-theta_h) Rz(-phi_h) wi: its components along the rotated frame's axes
    t = np.stack([ct * cp, ct * sp, -st], -1)
    b = np.stack([-sp, cp, np.zeros_like(sp)], -1)
    dx, dy, dz = (np.sum(wi * a, -1) for a in (t, b, h))
    theta_d = np.arccos(np.clip(dz, -1.0, 1.0))
    phi_d = np.mod(np.arctan2(dy, dx), np.pi)
    return theta_h, theta_d, phi_d


def continuous_indices(theta_h, theta_d, phi_d):
    """MERL's indices before truncation: (i, j, k) as floats."""
    i = np.sqrt(np.maximum(theta_h, 0.0) / (np.pi / 2)) * N_THETA_H
    j = theta_d / (np.pi / 2) * N_THETA_D
    k = phi_d / np.pi * N_PHI_D
    return i, j, k


def _directions(wo, wi):
    wo = np.asarray(wo, np.float64).reshape(-1, 3)
    wi = np.asarray(wi, np.float64).reshape(-1, 3)
    if wo.shape != wi.shape:
        raise ValueError(f"wo and wi must have the same shape (n, 3), got {wo.shape}, {wi.shape}")
    return wo, wi


def evaluate(table: np.ndarray, wo, wi, interpolation: str = "linear") -> np.ndarray:
    """f (n, 3) of a scaled table at unit direction pairs (MerlBRDF.eval)."""
    choice("interpolation", interpolation, INTERPOLATIONS)
    wo, wi = _directions(wo, wi)
    out = np.zeros((len(wo), 3))
    up = (wo[:, 2] > 0) & (wi[:, 2] > 0)
    if not up.any():
        return out
    i, j, k = continuous_indices(*half_diff(wo[up], wi[up]))
    if interpolation == "nearest":
        ii = np.clip(i.astype(np.int64), 0, N_THETA_H - 1)
        jj = np.clip(j.astype(np.int64), 0, N_THETA_D - 1)
        kk = np.clip(k.astype(np.int64), 0, N_PHI_D - 1)
        out[up] = np.maximum(table[:, ii, jj, kk].T, 0.0)
        return out
    i0 = np.minimum(np.floor(i).astype(np.int64), N_THETA_H - 1)
    j0 = np.minimum(np.floor(j).astype(np.int64), N_THETA_D - 1)
    k0 = np.floor(k).astype(np.int64) % N_PHI_D
    fi, fj, fk = np.clip(i - i0, 0, 1), np.clip(j - j0, 0, 1), k - np.floor(k)
    acc = np.zeros((len(i), 3))
    wsum = np.zeros((len(i), 3))
    for di, wi_ in ((0, 1 - fi), (1, fi)):
        ic = np.minimum(i0 + di, N_THETA_H - 1)
        for dj, wj in ((0, 1 - fj), (1, fj)):
            jc = np.minimum(j0 + dj, N_THETA_D - 1)
            for dk, wk in ((0, 1 - fk), (1, fk)):
                v = table[:, ic, jc, (k0 + dk) % N_PHI_D].T
                w = (wi_ * wj * wk)[:, None] * (v >= 0)
                acc += w * np.maximum(v, 0.0)
                wsum += w
    out[up] = np.where(wsum > 0, acc / np.where(wsum > 0, wsum, 1.0), 0.0)
    return out


# ---- tabulating an analytic BRDF ------------------------------------------------------


def cell_directions():
    """(wo, wi) (90 * 90 * 180, 3) at every cell's integer indices with phi_h = 0, in the
    table's order; wi is above the horizon, wo may not be."""
    th = (np.arange(N_THETA_H) / N_THETA_H) ** 2 * (np.pi / 2)
    td = np.arange(N_THETA_D) / N_THETA_D * (np.pi / 2)
    pd = np.arange(N_PHI_D) / N_PHI_D * np.pi
    th, td, pd = (a.reshape(-1) for a in np.meshgrid(th, td, pd, indexing="ij"))
    h = np.stack([np.sin(th), np.zeros_like(th), np.cos(th)], -1)
    t = np.stack([np.cos(th), np.zeros_like(th), -np.sin(th)], -1)
    b = np.array([0.0, 1.0, 0.0])
    sd = np.sin(td)
    wi = (sd * np.cos(pd))[:, None] * t + (sd * np.sin(pd))[:, None] * b + np.cos(td)[:, None] * h
    wo = 2.0 * np.sum(wi * h, -1, keepdims=True) * h - wi
    return wo, wi


def representable(table: np.ndarray) -> np.ndarray:
    """The values nearest ``table`` that a MERL file holds exactly (raw * scale)."""
    return (table / _SCALE) * _SCALE


def tabulate(fn: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """The scaled table (3, 90, 90, 180) of the BRDF ``fn(wo, wi) -> f (n, 3)``: a cell
    whose wo or wi lies below the horizon is missing (-1), as a measurement never sees
    it; the values are rounded to those a MERL file holds."""
    wo, wi = cell_directions()
    up = (wo[:, 2] > 0) & (wi[:, 2] > 0)
    vals = np.full((CELLS, 3), -1.0)
    f = np.asarray(fn(wo[up], wi[up]), np.float64)
    if f.shape != (int(up.sum()), 3) or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ValueError("fn must return finite non-negative f of shape (n, 3)")
    vals[up] = f
    table = vals.T.reshape(SHAPE)
    return np.where(table >= 0, representable(table), -1.0)


# ---- analytic BRDFs (f, not f cos; upper-hemisphere unit directions) ------------------


def _schlick(f0: np.ndarray, cos_d: np.ndarray) -> np.ndarray:
    return f0 + (1.0 - f0) * ((1.0 - cos_d) ** 5)[:, None]


def _dielectric(ior: float, cos_d: np.ndarray) -> np.ndarray:
    """Unpolarised Fresnel reflectance of a dielectric of index ``ior`` from air."""
    c = np.clip(cos_d, 0.0, 1.0)
    g = np.sqrt(np.maximum(ior * ior - 1.0 + c * c, 0.0))
    a, b = (g - c) / (g + c), (c * (g + c) - 1.0) / (c * (g - c) + 1.0)
    return 0.5 * a * a * (1.0 + b * b)


def _ggx_lobe(alpha: float, wo: np.ndarray, wi: np.ndarray):
    """(D G2 / (4 zo zi), cos theta_d): bsdf.h's GGX, height-correlated Smith."""
    h = wo + wi
    h = h / np.linalg.norm(h, axis=-1, keepdims=True)
    a2 = alpha * alpha
    t = a2 * h[:, 2] ** 2 + h[:, 0] ** 2 + h[:, 1] ** 2
    d = a2 / (np.pi * t * t)
    so = np.sqrt(wo[:, 2] ** 2 + a2 * (wo[:, 0] ** 2 + wo[:, 1] ** 2))
    si = np.sqrt(wi[:, 2] ** 2 + a2 * (wi[:, 0] ** 2 + wi[:, 1] ** 2))
    return d / (2.0 * (so * wi[:, 2] + si * wo[:, 2])), np.sum(wo * h, -1)


def ggx(alpha, color=(1.0, 1.0, 1.0), f0=None, ior=None):
    """GGX at ``alpha`` (= roughness^2) times ``color``: the kernel's ``ggx`` material
    without Fresnel, else times Schlick's Fresnel from ``f0`` (RGB) or a dielectric's
    of index ``ior``."""
    alpha = real("alpha", alpha, 0.0, 1.0, lo_open=True)
    color = np.array(rgb("color", color))
    f0 = None if f0 is None else np.array(rgb("f0", f0))
    ior = None if ior is None else real("ior", ior, 1.0, 10.0, lo_open=True)

    def fn(wo, wi):
        lobe, cos_d = _ggx_lobe(alpha, wo, wi)
        f = lobe[:, None] * color
        if f0 is not None:
            f = f * _schlick(f0, cos_d)
        if ior is not None:
            f = f * _dielectric(ior, cos_d)[:, None]
        return f

    return fn


def lambert(color=(0.8, 0.8, 0.8)):
    """color / pi."""
    c = np.array(rgb("color", color)) / np.pi
    return lambda wo, wi: np.broadcast_to(c, (len(wo), 3)).copy()


def oren_nayar(sigma, color=(0.8, 0.8, 0.8)):
    """Oren and Nayar's qualitative model (1994, eq. 30) at roughness ``sigma`` (radians)."""
    sigma = real("sigma", sigma, 0.0, np.pi / 2)
    c = np.array(rgb("color", color)) / np.pi
    s2 = sigma * sigma
    a, b = 1.0 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09)

    def fn(wo, wi):
        # sin(max theta) tan(min theta) cos(dphi) = (xo xi + yo yi) / max(zo, zi)
        proj = wo[:, 0] * wi[:, 0] + wo[:, 1] * wi[:, 1]
        term = np.maximum(proj, 0.0) / np.maximum(np.maximum(wo[:, 2], wi[:, 2]), 1e-12)
        return c * (a + b * term)[:, None]

    return fn


def plastic(color=(0.5, 0.1, 0.1), alpha=0.1, ior=1.5):
    """Two lobes: a Lambertian base of ``color`` seen through a dielectric GGX coat of
    ``alpha`` and index ``ior`` (the base weighted by the coat's transmission both ways)."""
    base = lambert(color)
    coat = ggx(alpha, ior=ior)
    ior = real("ior", ior, 1.0, 10.0, lo_open=True)

    def fn(wo, wi):
        t = (1 - _dielectric(ior, wo[:, 2])) * (1 - _dielectric(ior, wi[:, 2]))
        return base(wo, wi) * t[:, None] + coat(wo, wi)

    return fn


def near_mirror(alpha=0.02, f0=(0.95, 0.64, 0.54)):
    """A polished metal: GGX at a tiny ``alpha`` with Schlick's Fresnel from ``f0``
    (copper's by default)."""
    return ggx(alpha, f0=f0)


def make(fn: Callable) -> MerlBRDF:
    """A MerlBRDF holding the table of ``fn`` (tabulate, in memory)."""
    return MerlBRDF(tabulate(fn))
