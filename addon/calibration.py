"""The Cycles and EEVEE proxies of the Fast Lerp node: a few lobes that follow the incidence.

Cycles renders a Fast Lerp material with colour C and smoothness s, at a shading point
seen at cos(theta_o) = mu = N . Incoming, x = 1 - mu, as the cap proxy (CapTable):

    m   = clamp(DIFFUSE_MIX(s) + DIFFUSE_SLOPE(s) x, 0, 1),  M = MIRROR(s)
    A_i = clamp(CAP_i_SIZE(s) + CAP_i_SIZE_SLOPE(s) x, CAP_MIN_SIZE, 1),  rho_i = CAP_i_RAMP(s)
    k_i = clamp(CAP_i_BEND(s) + CAP_i_BEND_SLOPE(s) x, 0, 1),  N_i = normalize(N + k_i Incoming)
    BSDF = m Diffuse(C) + (1 - m) [M Glossy(C, roughness 0)
           + (1 - M) sum_i CAP_i_SHARE(s) cap_gain(A_i, rho_i)
                           Toon glossy(C, N_i, Size A_i (1 - rho_i), Smooth A_i rho_i)]

four toon caps (the shares sum to 1; cap_gain scales each to albedo 1 above its normal;
why caps, bench/cap_fit.py). EEVEE renders a Toon BSDF as a Diffuse BSDF, so it renders
the GGX proxy (ProxyTable) instead:

    m  = clamp(DIFFUSE_MIX(s) + DIFFUSE_SLOPE(s) x, 0, 1)
    g  = clamp(GLOSSY_2(s) + GLOSSY_2_SLOPE(s) x, 0, 1)
    k1 = clamp(BEND(s) + BEND_SLOPE(s) x, 0, 1), k2 the same of BEND_2, BEND_2_SLOPE
    N1 = normalize(N + k1 Incoming), N2 = normalize(N + k2 Incoming)
    BSDF = m Diffuse(C) + (1 - m) [(1 - g) GGX_ms(C, ROUGHNESS(s), N1)
                                   + g GGX_ms(C, ROUGHNESS_2(s), N2)]

(GGX_ms: the Glossy BSDF, Multiscatter GGX, with its Normal input). A normal bent toward
the viewer turns a lobe's mirror direction from the reflection of Incoming toward N, as
the lerp lobe leans toward the normal at oblique incidence (bench/lobe_fit.py). Every
column is piecewise linear in s between the knots of ``calibration_cap_table`` and
``calibration_table``, which bench/calibrate.py fits (README, "Calibration"). Both are
exact at s = 0 (m = 1) and s = 1 (a mirror: M = 1; r = 0, m = g = 0, no bend).
No bpy here: nodes.py builds the node tree from ``CAP_TABLE`` and ``TABLE``,
osl/fast_lerp.osl carries CAP_TABLE's columns.
"""

from __future__ import annotations

import bisect
import hashlib
import math

import numpy as np

from . import calibration_cap_table, calibration_table

# Column name: (what it is, whether it must lie in [0, 1]).
COLUMNS = {
    "ROUGHNESS": "Multiscatter GGX roughness of the first glossy lobe",
    "DIFFUSE_MIX": "diffuse weight at normal incidence",
    "DIFFUSE_SLOPE": "change of the diffuse weight per unit of 1 - mu",
    "ROUGHNESS_2": "roughness of the second glossy lobe",
    "GLOSSY_2": "share of the glossy weight in the second lobe at normal incidence",
    "GLOSSY_2_SLOPE": "change of that share per unit of 1 - mu",
    "BEND": "bend k of the first glossy lobe's normal, normalize(N + k Incoming), at normal incidence",
    "BEND_SLOPE": "change of that bend per unit of 1 - mu",
    "BEND_2": "bend of the second glossy lobe's normal at normal incidence",
    "BEND_2_SLOPE": "change of that bend per unit of 1 - mu",
}
SLOPES = ("DIFFUSE_SLOPE", "GLOSSY_2_SLOPE", "BEND_SLOPE", "BEND_2_SLOPE")


def check_table(knots, *columns, bounded=None) -> None:
    """ValueError unless knots rise strictly from 0 to 1 and each column matches in length;
    columns flagged in ``bounded`` (all by default) must lie in [0, 1], the others in [-1, 1]."""
    if len(knots) < 2 or knots[0] != 0.0 or knots[-1] != 1.0:
        raise ValueError(f"calibration knots must run from 0 to 1, got {knots!r}")
    if any(b <= a for a, b in zip(knots, knots[1:], strict=False)):
        raise ValueError(f"calibration knots must rise strictly, got {knots!r}")
    bounded = bounded or [True] * len(columns)
    for column, unit in zip(columns, bounded, strict=True):
        if len(column) != len(knots):
            raise ValueError(
                f"a calibration column has {len(column)} values for {len(knots)} knots"
            )
        lo = 0.0 if unit else -1.0
        if any(not lo <= v <= 1.0 for v in column):
            raise ValueError(f"calibration values must lie in [{lo:g}, 1], got {column!r}")


def piecewise_linear(knots, values, x: float) -> float:
    """The polyline through (knots, values) at x, constant beyond the ends."""
    x = min(max(float(x), knots[0]), knots[-1])
    i = min(max(bisect.bisect_right(knots, x) - 1, 0), len(knots) - 2)
    t = (x - knots[i]) / (knots[i + 1] - knots[i])
    return values[i] + t * (values[i + 1] - values[i])


def _unit(x: float) -> float:
    return min(max(x, 0.0), 1.0)


class _Table:
    """Knots and the columns ``COLUMNS`` of a proxy (the bounded ones in [0, 1], ``SLOPES``
    in [-1, 1]), piecewise linear in s."""

    COLUMNS: dict = {}
    SLOPES: tuple = ()
    KIND = "proxy"

    def __init__(self, knots, columns: dict):
        missing = set(self.COLUMNS) - set(columns)
        if missing:
            raise ValueError(f"a {self.KIND} table needs the columns {sorted(missing)}")
        self.knots = tuple(float(k) for k in knots)
        self.columns = {name: tuple(float(v) for v in columns[name]) for name in self.COLUMNS}
        check_table(self.knots, *self.columns.values(),
                    bounded=[n not in self.SLOPES for n in self.COLUMNS])  # fmt: skip
        self._check()
        text = repr((self.knots, tuple(self.columns.values())))
        # Names the table: a node tree built from another table gets another name (nodes.py).
        self.version = hashlib.sha1(text.encode()).hexdigest()[:8]

    def _check(self) -> None:
        """ValueError where the columns break a rule of this kind of table."""

    @classmethod
    def from_module(cls, module):
        return cls(module.SMOOTHNESS, {name: getattr(module, name) for name in cls.COLUMNS})

    def value(self, name: str, s: float) -> float:
        """Column ``name`` at smoothness s."""
        return piecewise_linear(self.knots, self.columns[name], s)

    def line(self, name: str, slope: str, s: float, mu: float) -> float:
        """clamp(name(s) + slope(s) (1 - mu))."""
        x = 1.0 - _unit(mu)
        return _unit(self.value(name, s) + self.value(slope, s) * x)


class ProxyTable(_Table):
    """The knots and the COLUMNS of the GGX proxy; evaluates its lobes at (s, mu)."""

    COLUMNS = COLUMNS
    SLOPES = SLOPES

    def diffuse_weight(self, s: float, mu: float) -> float:
        """m(s, mu), the Diffuse BSDF's weight."""
        return self.line("DIFFUSE_MIX", "DIFFUSE_SLOPE", s, mu)

    def second_share(self, s: float, mu: float) -> float:
        """g(s, mu), the second glossy lobe's share of the glossy weight."""
        return self.line("GLOSSY_2", "GLOSSY_2_SLOPE", s, mu)

    def bend(self, s: float, mu: float, lobe: int = 1) -> float:
        """k of glossy lobe 1 or 2 at (s, mu): its normal is normalize(N + k Incoming)."""
        prefix = "BEND" if lobe == 1 else "BEND_2"
        return self.line(prefix, f"{prefix}_SLOPE", s, mu)

    def terms(self, s: float, mu: float):
        """[(weight, 'diffuse' | 'ggx', roughness)]: the proxy's lobes at (s, mu)."""
        m, g = self.diffuse_weight(s, mu), self.second_share(s, mu)
        return [
            (m, "diffuse", None),
            ((1.0 - m) * (1.0 - g), "ggx", self.value("ROUGHNESS", s)),
            ((1.0 - m) * g, "ggx", self.value("ROUGHNESS_2", s)),
        ]


CAP_COUNT = 4
CAP_MIN_SIZE = 0.004  # no cap narrower than 0.36 degrees (and cap_gain stays defined)
CAP_COLUMNS = {
    "DIFFUSE_MIX": "diffuse weight at normal incidence",
    "DIFFUSE_SLOPE": "change of the diffuse weight per unit of 1 - mu",
    "MIRROR": "weight of the ideal mirror in the glossy part (1 at s = 1 only)",
    **{
        f"CAP_{i}_{key}": f"cap {i}: {what}"
        for i in range(1, CAP_COUNT + 1)
        for key, what in (
            ("SHARE", "share of the glossy weight (the shares sum to 1)"),
            ("SIZE", "outer angle / 90 degrees at normal incidence"),
            ("SIZE_SLOPE", "change of that per unit of 1 - mu"),
            ("BEND", "bend k of its normal, normalize(N + k Incoming), at normal incidence"),
            ("BEND_SLOPE", "change of that bend per unit of 1 - mu"),
            ("RAMP", "share of the outer angle over which the intensity falls linearly to 0"),
        )
    },
}
CAP_SLOPES = tuple(name for name in CAP_COLUMNS if name.endswith("_SLOPE"))


def clamp_line(a, b, x):
    """clamp(a + b x, 0, 1) elementwise: the proxies' weights, bends and sizes along x = 1 - mu."""
    return np.clip(a + b * np.asarray(x, dtype=float), 0.0, 1.0)


def cap_gain(size: float, ramp: float) -> float:
    """1 / albedo of Cycles' toon cap of outer angle A = size * pi / 2 whose last ``ramp`` of A
    falls linearly (before its horizon clips it): (1 - cos A) / (1 - cos(A_m) sinc(y)), with
    y = A ramp / 2 and A_m = A - y, written without cancellation (1 - sinc y by its series)."""
    outer = min(max(float(size), 0.0), 1.0) * math.pi / 2.0
    y = outer * min(max(float(ramp), 0.0), 1.0) / 2.0
    middle = outer - y
    y2 = y * y
    one_minus_sinc = y2 * (1.0 / 6.0 - y2 * (1.0 / 120.0 - y2 / 5040.0))
    den = 2.0 * math.sin(middle / 2.0) ** 2 + math.cos(middle) * one_minus_sinc
    num = 2.0 * math.sin(outer / 2.0) ** 2
    return num / den


class CapTable(_Table):
    """The knots and CAP_COLUMNS of the Cycles proxy; evaluates its lobes at (s, mu)."""

    COLUMNS = CAP_COLUMNS
    SLOPES = CAP_SLOPES
    KIND = "cap proxy"

    def _check(self) -> None:
        for j, s in enumerate(self.knots):
            total = sum(self.columns[f"CAP_{i}_SHARE"][j] for i in range(1, CAP_COUNT + 1))
            if abs(total - 1.0) > 1e-3:
                raise ValueError(f"the cap shares at s = {s:g} sum to {total:.4f}, not 1")

    def terms(self, s: float, mu: float):
        """[(weight, 'diffuse' | 'mirror' | 'cap', (size, ramp, bend) or None)] at (s, mu);
        a cap's weight includes cap_gain."""
        m, mirror = self.line("DIFFUSE_MIX", "DIFFUSE_SLOPE", s, mu), self.value("MIRROR", s)
        out = [(m, "diffuse", None), ((1.0 - m) * mirror, "mirror", None)]
        for i in range(1, CAP_COUNT + 1):
            size = max(self.line(f"CAP_{i}_SIZE", f"CAP_{i}_SIZE_SLOPE", s, mu), CAP_MIN_SIZE)
            ramp = self.value(f"CAP_{i}_RAMP", s)
            share = (1.0 - m) * (1.0 - mirror) * self.value(f"CAP_{i}_SHARE", s)
            out.append((share * cap_gain(size, ramp), "cap",
                        (size, ramp, self.line(f"CAP_{i}_BEND", f"CAP_{i}_BEND_SLOPE", s, mu))))  # fmt: skip
        return out


TABLE = ProxyTable.from_module(calibration_table)
CAP_TABLE = CapTable.from_module(calibration_cap_table)
SMOOTHNESS: tuple[float, ...] = TABLE.knots
RESIDUAL: tuple[float, ...] = tuple(calibration_table.RESIDUAL)
VERSION = f"{CAP_TABLE.version}{TABLE.version}"


def proxy_roughness(s: float) -> float:
    """One roughness standing for the proxy's glossy part at smoothness s: its two lobes'
    roughnesses weighted by their shares at normal incidence (the compare command's kernel
    GGX runs at it)."""
    g = TABLE.second_share(s, 1.0)
    return (1.0 - g) * TABLE.value("ROUGHNESS", s) + g * TABLE.value("ROUGHNESS_2", s)


def proxy_diffuse_mix(s: float, mu: float = 1.0) -> float:
    """Weight of the Diffuse BSDF in the proxy at smoothness s, seen at cos(theta_o) = mu."""
    return TABLE.diffuse_weight(s, mu)


def proxy_terms(s: float, mu: float):
    """The proxy's lobes [(weight, 'diffuse' | 'ggx', roughness)] at (s, mu)."""
    return TABLE.terms(s, mu)


def simple_roughness(s: float) -> float:
    """Roughness of the first, uncalibrated mapping (1 - s), kept for comparisons."""
    return 1.0 - min(max(float(s), 0.0), 1.0)


def simple_diffuse_mix(s: float) -> float:
    """Diffuse weight of the first, uncalibrated mapping (1 - s), kept for comparisons."""
    return 1.0 - min(max(float(s), 0.0), 1.0)
