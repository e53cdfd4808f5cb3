"""Smoke test of the benchmark script: it runs to the end and prints its tables.

Nothing here looks at a time: machines are noisy, and speed is the benchmark's business,
not the tests' (DESIGN.md, verification policy).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmark_quick_run_prints_the_tables():
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick"],
                          cwd=ROOT, env=dict(os.environ), capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout
    assert "| benchmark | coopdyn | peer | peer time | ratio | target | met |" in out
    for section in ("## Targets", "## Peers", "## Agreement", "## Kinematics",
                    "## Scaling: cost per call vs joints per arm", "## Start-up"):
        assert section in out, f"missing section {section!r}"
    assert "Traceback" not in proc.stderr
