"""benchmarks/run_all.py at its smallest: every benchmark still runs and reports its numbers
(no thresholds: speed is checked by the full run, BENCHMARKS.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

RUN_ALL = Path(__file__).resolve().parents[2] / "benchmarks" / "run_all.py"


@pytest.mark.slow
def test_every_benchmark_runs_and_reports(tmp_path: Path):
    out = tmp_path / "run_all.json"
    done = subprocess.run([sys.executable, str(RUN_ALL), "--smoke", "--out", str(out)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    report = json.loads(out.read_text())
    failed = {name: r.get("stderr_tail") for name, r in report["results"].items() if r["exit"] != 0}
    assert not failed, failed
    summary = report["summary"]
    keys = ("astar_over_pyastar2d_max", "neural_over_astar_median_real_maps", "dwa_cycle_ms", "learned_cycle_ms")
    for key in (*keys, "suite_barn_wall_s"):
        assert math.isfinite(summary[key]) and summary[key] > 0, key
    assert all(r["peak_rss_mb"] > 0 for r in report["results"].values())
    assert set(summary["neural_over_astar_median_by_side"]) == {"100"}
