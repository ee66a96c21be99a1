"""The Cycles/EEVEE proxy of the Fast Lerp node: a few lobes whose weights follow the incidence.

Cycles and EEVEE render a Fast Lerp material with colour C and smoothness s, at a
shading point seen at cos(theta_o) = mu = N . Incoming, as

    m  = clamp(DIFFUSE_MIX(s) + DIFFUSE_SLOPE(s) (1 - mu), 0, 1)
    g  = clamp(GLOSSY_2(s) + GLOSSY_2_SLOPE(s) (1 - mu), 0, 1)
    k1 = clamp(BEND(s) + BEND_SLOPE(s) (1 - mu), 0, 1), k2 the same of BEND_2, BEND_2_SLOPE
    N1 = normalize(N + k1 Incoming), N2 = normalize(N + k2 Incoming)
    BSDF = m Diffuse(C) + (1 - m) [(1 - g) GGX_ms(C, ROUGHNESS(s), N1)
                                   + g GGX_ms(C, ROUGHNESS_2(s), N2)]

(GGX_ms: the Glossy BSDF, Multiscatter GGX, with its Normal input), every column
piecewise linear in s between the knots of ``calibration_table``, which
bench/calibrate.py fits (README, "Calibration"). The lerp lobe leans toward the normal
at oblique incidence where a microfacet lobe leans toward the horizon: a glossy lobe
about a normal bent toward the viewer turns its mirror direction from the reflection of
Incoming toward N (bench/lobe_fit.py). Exact at s = 0 (m = 1) and s = 1 (r = 0,
m = g = 0, no bend).
No bpy here: nodes.py builds the node tree from ``TABLE``, osl/fast_lerp.osl carries
the same columns.
"""

from __future__ import annotations

import bisect
import hashlib

from . import calibration_table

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


class ProxyTable:
    """The knots and the COLUMNS of a proxy; evaluates its lobes at (s, mu)."""

    def __init__(self, knots, columns: dict):
        missing = set(COLUMNS) - set(columns)
        if missing:
            raise ValueError(f"a proxy table needs the columns {sorted(missing)}")
        self.knots = tuple(float(k) for k in knots)
        self.columns = {name: tuple(float(v) for v in columns[name]) for name in COLUMNS}
        check_table(self.knots, *self.columns.values(), bounded=[n not in SLOPES for n in COLUMNS])
        text = repr((self.knots, tuple(self.columns.values())))
        # Names the table: a node tree built from another table gets another name (nodes.py).
        self.version = hashlib.sha1(text.encode()).hexdigest()[:8]

    @classmethod
    def from_module(cls, module) -> ProxyTable:
        return cls(module.SMOOTHNESS, {name: getattr(module, name) for name in COLUMNS})

    def value(self, name: str, s: float) -> float:
        """Column ``name`` at smoothness s."""
        return piecewise_linear(self.knots, self.columns[name], s)

    def diffuse_weight(self, s: float, mu: float) -> float:
        """m(s, mu), the Diffuse BSDF's weight."""
        x = 1.0 - _unit(mu)
        return _unit(self.value("DIFFUSE_MIX", s) + self.value("DIFFUSE_SLOPE", s) * x)

    def second_share(self, s: float, mu: float) -> float:
        """g(s, mu), the second glossy lobe's share of the glossy weight."""
        x = 1.0 - _unit(mu)
        return _unit(self.value("GLOSSY_2", s) + self.value("GLOSSY_2_SLOPE", s) * x)

    def bend(self, s: float, mu: float, lobe: int = 1) -> float:
        """k of glossy lobe 1 or 2 at (s, mu): its normal is normalize(N + k Incoming)."""
        x = 1.0 - _unit(mu)
        prefix = "BEND" if lobe == 1 else "BEND_2"
        return _unit(self.value(prefix, s) + self.value(f"{prefix}_SLOPE", s) * x)

    def terms(self, s: float, mu: float):
        """[(weight, 'diffuse' | 'ggx', roughness)]: the proxy's lobes at (s, mu)."""
        m, g = self.diffuse_weight(s, mu), self.second_share(s, mu)
        return [
            (m, "diffuse", None),
            ((1.0 - m) * (1.0 - g), "ggx", self.value("ROUGHNESS", s)),
            ((1.0 - m) * g, "ggx", self.value("ROUGHNESS_2", s)),
        ]


TABLE = ProxyTable.from_module(calibration_table)
SMOOTHNESS: tuple[float, ...] = TABLE.knots
RESIDUAL: tuple[float, ...] = tuple(calibration_table.RESIDUAL)
VERSION = TABLE.version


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
