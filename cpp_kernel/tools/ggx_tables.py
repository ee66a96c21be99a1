"""Writes include/fastlerp/ggx_tables.h: the GGX albedo tables of Cycles' energy compensation.

    python cpp_kernel/tools/ggx_tables.py            # rewrite the header (~2 min, numpy; then make format)
    python cpp_kernel/tools/ggx_tables.py --check    # compare a sample of entries with the header

The tables are defined as Cycles' intern/cycles/app/cycles_precompute.cpp defines its
ggx_E, ggx_Eavg and ggx_gen_schlick_ior_s (same axes, same clamps, same integrands), but
integrated by a deterministic midpoint rule over the visible-normal sample square (GRID_E,
GRID_S nodes a side) instead of Cycles' 2^20-2^26 Sobol samples; their sums differ from
Cycles' (849.736, 25.879, 184.247) by under 4e-5 an entry:

  ggx_E[mu][rough]          E(mu) = the single-scattering GGX albedo at alpha = rough^2 seen at
                            cos(theta_o) = mu: the mean over visible normals of G2 / G1(wo)
                            (0 where the reflection falls below the surface);
  ggx_Eavg[rough]           the integral over mu in [0, 1] of 2 mu E(mu);
  ggx_gen_schlick_ior_s     the mean over visible normals (0 below the surface) of
  [z][mu][rough]            s(h) = (F(wo.h, ior) - F0) / (1 - F0) clamped to [0, 1], F the
                            dielectric Fresnel, F0 its value at normal incidence, and
                            ior = ior_from_F0(z^4): Principled's layering albedo is
                            mix(F0, 1, s) (bsdf_microfacet_estimate_albedo).
Grid node i of an axis of n nodes is i / (n - 1), clamped to [1e-4, 1] for rough and mu and to
[1e-4, 0.99] for z, as Cycles'; the kernel reads them with Cycles' linear lookup
(principled.h: fl_table_read*).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

HEADER = os.path.join(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
    "include",
    "fastlerp",
    "ggx_tables.h",
)
N_E, N_S = 32, 16
GRID_E = 512  # midpoint nodes per axis of the visible-normal sample square (E: ~1e-5)
GRID_S = 256  # (s: ~1e-5)


def ior_from_f0(f0):
    r = np.sqrt(np.clip(f0, 0.0, 0.99))
    return (1.0 + r) / (1.0 - r)


def fresnel_dielectric(c, eta):
    """Unpolarised dielectric Fresnel reflectance at cosine c (Cycles' fresnel_dielectric_cos)."""
    g2 = eta * eta - 1.0 + c * c
    g = np.sqrt(np.maximum(g2, 0.0))
    a = (g - c) / (g + c)
    b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0)
    return np.where(g2 > 0.0, 0.5 * a * a * (1.0 + b * b), 1.0)


def _unit_square(n):
    u = (np.arange(n) + 0.5) / n
    u1, u2 = np.meshgrid(u, u, indexing="ij")
    return u1.ravel(), u2.ravel()


def visible_normal_reflections(mu: float, alpha: float, n: int):
    """(cos(wo, h), wi.z, weight G2 / G1(wo)) of the reflections of wo = (sin, 0, mu) about the
    visible normals of GGX(alpha) at n x n midpoints of the sample square (Heitz 2018)."""
    u1, u2 = _unit_square(n)
    wo = np.array([np.sqrt(max(1.0 - mu * mu, 0.0)), 0.0, mu])
    vh = np.array([alpha * wo[0], alpha * wo[1], wo[2]])
    vh /= np.linalg.norm(vh)
    lensq = vh[0] ** 2 + vh[1] ** 2
    t1 = np.array([-vh[1], vh[0], 0.0]) / np.sqrt(lensq) if lensq > 1e-14 else np.array([1.0, 0, 0])
    t2 = np.cross(vh, t1)
    r = np.sqrt(u1)
    phi = 2.0 * np.pi * u2
    p1, p2 = r * np.cos(phi), r * np.sin(phi)
    s = 0.5 * (1.0 + vh[2])
    p2 = (1.0 - s) * np.sqrt(np.maximum(1.0 - p1 * p1, 0.0)) + s * p2
    p3 = np.sqrt(np.maximum(1.0 - p1 * p1 - p2 * p2, 0.0))
    nh = p1[:, None] * t1 + p2[:, None] * t2 + p3[:, None] * vh
    h = np.stack([alpha * nh[:, 0], alpha * nh[:, 1], np.maximum(nh[:, 2], 0.0)], axis=1)
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    cos_oh = h @ wo
    wi_z = 2.0 * cos_oh * h[:, 2] - mu
    wi_xy2 = 1.0 - np.minimum(wi_z * wi_z, 1.0)

    def lam(z, xy2):
        return 0.5 * (np.sqrt(1.0 + alpha * alpha * xy2 / np.maximum(z * z, 1e-300)) - 1.0)

    lam_o = lam(mu, 1.0 - mu * mu)
    valid = wi_z > 0.0
    lam_i = lam(np.where(valid, wi_z, 1.0), wi_xy2)
    weight = np.where(valid, (1.0 + lam_o) / (1.0 + lam_o + lam_i), 0.0)
    return cos_oh, valid, weight


def axis(n: int, hi=1.0):
    return np.clip(np.arange(n) / (n - 1), 1e-4, hi)


def table_e(rough: float, mu: float) -> float:
    _, _, w = visible_normal_reflections(mu, rough * rough, GRID_E)
    return min(float(w.mean()), 1.0)


def table_eavg(rough: float) -> float:
    x, wts = np.polynomial.legendre.leggauss(48)
    mus = 0.5 * (x + 1.0)
    return min(
        float(sum(0.5 * wt * 2.0 * m * table_e(rough, m) for m, wt in zip(mus, wts, strict=True))),
        1.0,
    )


def table_s(rough: float, mu: float, z: float) -> float:
    ior = float(ior_from_f0(z**4))
    f0 = ((ior - 1.0) / (ior + 1.0)) ** 2
    cos_oh, valid, _ = visible_normal_reflections(mu, rough * rough, GRID_S)
    s = np.clip((fresnel_dielectric(np.clip(cos_oh, 0.0, 1.0), ior) - f0) / (1.0 - f0), 0.0, 1.0)
    return min(float(np.where(valid, s, 0.0).mean()), 1.0)


def tables():
    rough_e, mu_e = axis(N_E), axis(N_E)
    rough_s, mu_s, z_s = axis(N_S), axis(N_S), axis(N_S, 0.99)
    e = [table_e(r, m) for m in mu_e for r in rough_e]
    eavg = [table_eavg(r) for r in rough_e]
    s = [table_s(r, m, z) for z in z_s for m in mu_s for r in rough_s]
    return {"ggx_E": e, "ggx_Eavg": eavg, "ggx_gen_schlick_ior_s": s}


NAMES = ("ggx_E", "ggx_Eavg", "ggx_gen_schlick_ior_s")


def header_text(data: dict) -> str:
    """The header: the tables one after another in fl_ggx_tables, each at its FL_TABLE_* offset."""
    out = [
        "/* GGX albedo tables of Cycles' energy compensation, generated by",
        " * cpp_kernel/tools/ggx_tables.py (do not edit; its docstring defines each table).",
        " * One array, each table at its FL_TABLE_* offset: C++ reads it here; the Vulkan",
        " * shader reads the same words from the head of the texel pool, where the packing",
        " * puts _core.GGX_TABLES (a constant array this large stalls shader compilers). */",
        "#ifndef FASTLERP_GGX_TABLES_H",
        "#define FASTLERP_GGX_TABLES_H",
        "",
        '#include "common.h"',
        "",
        f"#define FL_GGX_E_SIZE {N_E} /* ggx_E[mu][rough], ggx_Eavg[rough] */",
        f"#define FL_GGX_S_SIZE {N_S} /* ggx_gen_schlick_ior_s[z][mu][rough] */",
    ]
    offset = 0
    for name in NAMES:
        out.append(f"#define FL_TABLE_{name.upper()} {offset}")
        offset += len(data[name])
    out.append(f"#define FL_GGX_TABLES_WORDS {offset}")
    values = [v for name in NAMES for v in data[name]]
    body = ", ".join(f"{v:.6f}f" for v in values)
    out += [
        "",
        "#ifdef __cplusplus",
        "FL_NAMESPACE_BEGIN",
        "static const float fl_ggx_tables[FL_GGX_TABLES_WORDS] = {",
        body,
        "};",
        "FL_NAMESPACE_END",
        "#endif",
        "",
        "#endif /* FASTLERP_GGX_TABLES_H */",
        "",
    ]
    return "\n".join(out)


def read_header(path=HEADER) -> dict:
    """The tables of the header: name -> numpy array."""
    text = open(path, encoding="utf-8").read()
    start = text.index("fl_ggx_tables[")
    start = text.index("{", start) + 1
    body = text[start : text.index("}", start)]
    values = np.array([float(v.strip().rstrip("f")) for v in body.split(",") if v.strip()])
    sizes = {"ggx_E": N_E * N_E, "ggx_Eavg": N_E, "ggx_gen_schlick_ior_s": N_S**3}
    found, offset = {}, 0
    for name in NAMES:
        found[name] = values[offset : offset + sizes[name]]
        offset += sizes[name]
    return found


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true", help="recompute a sample, compare")
    args = parser.parse_args(argv)
    if args.check:
        t = read_header()
        rng = np.random.default_rng(1)
        worst = 0.0
        for _ in range(12):
            i, j = rng.integers(N_E, size=2)
            worst = max(worst, abs(t["ggx_E"][j * N_E + i] - table_e(axis(N_E)[i], axis(N_E)[j])))
            a, b, c = rng.integers(N_S, size=3)
            got = t["ggx_gen_schlick_ior_s"][(c * N_S + b) * N_S + a]
            worst = max(worst, abs(got - table_s(axis(N_S)[a], axis(N_S)[b], axis(N_S, 0.99)[c])))
        print(f"largest difference {worst:.2e}")
        return 0 if worst < 1e-5 else 1
    text = header_text(tables())
    with open(HEADER, "w", encoding="utf-8") as f:
        f.write(text)
    print(f"wrote {HEADER}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
