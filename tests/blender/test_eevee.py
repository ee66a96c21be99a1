"""EEVEE renders the Fast Lerp node's proxy headless (Mesa's llvmpipe through EGL on a machine
without a GPU) within a timeout, and at s = 0, where the proxy is a pure Diffuse BSDF, agrees
with Cycles; the node tree's engine switch reads 1 in EEVEE and 0 in Cycles."""

import json
import os
import subprocess
import sys

from conftest import ROOT

TIMEOUT_S = 120
# EEVEE is a rasteriser: the area light's diffuse through its LTC approximation, the world
# through its light probe's spherical harmonics, the film through a 1.5-pixel filter where
# Cycles has a 1-pixel box. Measured here 1.3% on the sphere (EEVEE 1.1% darker), Cycles' own
# noise 0.07%. A node tree EEVEE cannot compile (its pink error shader) or an unlit sphere
# fail this bound by far; so does EEVEE's image scaled by 0.98 or 1.04 (3.2%, measured).
TOLERANCE = 0.03


def test_eevee_renders_the_proxy_headless_matches_cycles_at_s_0_and_takes_the_ggx_half(tmp_path):
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "eevee_render.py")
    path = os.pathsep.join([ROOT, os.path.join(ROOT, "tests")])
    env = dict(os.environ, HOME=str(tmp_path), PYTHONPATH=path)
    try:
        run = subprocess.run(
            [sys.executable, script], env=env, capture_output=True, text=True,
            timeout=TIMEOUT_S,
        )  # fmt: skip
    except subprocess.TimeoutExpired as exc:
        raise AssertionError(f"EEVEE did not finish a 32-pixel render in {TIMEOUT_S} s") from exc
    lines = [line for line in run.stdout.splitlines() if line.startswith("VERDICT ")]
    assert lines, f"no verdict (exit {run.returncode}):\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}"
    verdict = json.loads(lines[-1][len("VERDICT ") :])
    assert verdict["ok"], verdict
    assert verdict["error"] < TOLERANCE, verdict
    # EEVEE renders the GGX half (a Toon BSDF would be a Diffuse one there), Cycles the caps.
    assert abs(verdict["switch_eevee"] - 1.0) < 1e-3, verdict
    assert abs(verdict["switch_cycles"]) < 1e-6, verdict
