"""Measured BRDFs (the kernel's ``measured`` material): storage, table build time, the
quality of the table sampling, and render speed against the analytic GGX it came from.

Prints, from one run, for five tabulated BRDFs (fastlerp_kernel.merl's makers, from
diffuse to near mirror): the bytes of the MERL file, of the kernel's float32 table and
of its sampling tables; the seconds to tabulate and to build the sampling tables; the
coefficient of variation of the sample weight f cos / pdf at 0, 45 and 85 degrees
(0 would be perfect importance sampling), beside GGX's own visible-normal sampler for
the GGX table. Then, side by side in this run, the 64 x 64 sphere-and-plane render
(area light, 64 spp, 4 bounces, one thread) of a tabulated GGX and of the analytic GGX
material: seconds and their ratio, in both modes. Not a timed test.

    python -m bench.measured
"""

from __future__ import annotations

import math
import time

import fastlerp_kernel as fk
import numpy as np
from fastlerp_kernel import merl
from fastlerp_kernel.procedural import lit_sphere_scene
from fastlerp_kernel.sampling import sample_measured

GGX_ROUGHNESS = 0.4
BRDFS = {
    "lambert": merl.lambert((0.8, 0.8, 0.8)),
    "oren-nayar 0.5": merl.oren_nayar(0.5),
    "plastic a=0.05": merl.plastic((0.6, 0.2, 0.1), alpha=0.05),
    f"ggx a={GGX_ROUGHNESS**2:g}": merl.ggx(GGX_ROUGHNESS**2),
    "near mirror a=0.02": merl.near_mirror(0.02),
}
INCIDENCES = (0.0, 45.0, 85.0)
SAMPLES = 200_000


def wo_at(deg: float) -> np.ndarray:
    t = math.radians(deg)
    return np.array([math.sin(t), 0.0, math.cos(t)])


def cv(weight: np.ndarray) -> float:
    w = weight[weight > 0]
    return float(w.std() / w.mean())


def main() -> None:
    print(f"measured BRDFs: {SAMPLES} samples per incidence; MERL file {merl.FILE_BYTES:,} bytes")
    head = "BRDF                  tabulate s  tables s  table MiB  sampling MiB  weight CV at "
    print(head + ", ".join(f"{d:g}" for d in INCIDENCES) + " deg")
    made = {}
    for name, fn in BRDFS.items():
        t0 = time.perf_counter()
        brdf = merl.make(fn)
        t1 = time.perf_counter()
        brdf.block()
        t2 = time.perf_counter()
        made[name] = brdf
        table, sampling = brdf.kernel_bytes
        cvs = [cv(sample_measured(brdf, wo_at(d), SAMPLES, 1)[2]) for d in INCIDENCES]
        print(
            f"{name:20s}  {t1 - t0:10.2f}  {t2 - t1:8.3f}  {table / 2**20:9.2f}  "
            f"{sampling / 2**20:12.3f}  " + ", ".join(f"{c:.3f}" for c in cvs)
        )
    alpha = GGX_ROUGHNESS**2
    ggx_cvs = [cv(fk.sample_ggx(wo_at(d), alpha, SAMPLES, 1)[1]) for d in INCIDENCES]
    print(
        f"{'(GGX own sampler)':20s}  {'':10s}  {'':8s}  {'':9s}  {'':12s}  "
        + ", ".join(f"{c:.3f}" for c in ggx_cvs)
    )

    print("\nrender, 64 x 64, 64 spp, 4 bounces, 1 thread: tabulated GGX against analytic GGX")
    measured = {"type": "measured", "brdf": made[f"ggx a={alpha:g}"]}
    analytic = {"type": "ggx", "roughness": GGX_ROUGHNESS}
    for mode in ("nee", "paper"):
        secs = {}
        for label, m in (("measured", measured), ("analytic", analytic)):
            prepared = fk.prepare(lit_sphere_scene(m, "area", 64, 64))
            best = math.inf
            for seed in range(3):
                t0 = time.perf_counter()
                fk.render(prepared, samples=64, max_bounces=4, mode=mode, seed=seed, threads=1)
                best = min(best, time.perf_counter() - t0)
            secs[label] = best
        print(
            f"{mode:5s}: measured {secs['measured']:.3f} s, analytic {secs['analytic']:.3f} s, "
            f"measured / analytic {secs['measured'] / secs['analytic']:.2f}x"
        )


if __name__ == "__main__":
    main()
