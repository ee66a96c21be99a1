"""bench/paper_table.py end to end in its --quick form: two tabulated materials rendered
measured and as their Fast Lerp fits in both modes, the table printed and the JSON written
with every figure finite (the full run is `make paper-table`)."""

import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_quick_paper_table_runs_end_to_end(tmp_path):
    output = tmp_path / "paper_table.json"
    env = dict(os.environ, HOME=str(tmp_path))
    run = subprocess.run(
        [sys.executable, "-m", "bench.paper_table", "--quick", "--output", str(output)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    rows = json.loads(output.read_text())["materials"]
    assert [r["material"] for r in rows] == ["chalk", "polished metal"]
    for r in rows:
        assert r["storage_bytes"]["merl_file"] == 34_992_012
        assert r["storage_bytes"]["fast_lerp"] == 16
        for mode in ("nee", "paper"):
            figures = [r[mode][k] for k in ("relative_error", "noise_floor", "equal_spp_speedup")]
            assert all(isinstance(x, float) and math.isfinite(x) and x > 0 for x in figures), r
        assert f"| {r['material']} |" in run.stdout
    assert rows[0]["fit"]["s"] < 0.01  # Lambert is the lerp lobe at s = 0
    assert rows[0]["nee"]["relative_error"] < 0.05
