"""docs/studies.md quotes the recorded 10^4-sample cluster run and the loop benchmark.

The numbers of its "On a cluster" paragraph are those of
``benchmarks/results/dask_monte_carlo_10k.json`` (written by ``examples/dask_monte_carlo.py
--summary``) and of ``benchmarks/results/loop.json``, formatted here by hand.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _flat(text: str) -> str:
    return re.sub(r"\s+", " ", text)


def test_the_cluster_paragraph_is_the_recorded_run():
    run = json.loads((ROOT / "benchmarks" / "results" / "dask_monte_carlo_10k.json").read_text())
    docs = _flat((ROOT / "docs" / "studies.md").read_text())
    assert run["samples"] == 10000 and run["runs"] == 3 * run["samples"]
    assert run["samples_per_s"] == run["samples"] / run["wall_s"]
    expected = (f"({run['date']}, `benchmarks/results/dask_monte_carlo_10k.json`), "
                f"{run['samples']} samples ({run['runs']} closed-loop runs of "
                f"{run['duration_s']:g} s) took {run['wall_s']:.0f} s on {run['workers']} worker "
                f"processes, {run['samples_per_s']:.1f} samples per second, at a load average "
                f"of {run['load_average']:.1f} when it started")
    assert expected in docs
    assert f"so 1000 samples take about {1000 / run['samples_per_s']:.0f} s" in docs
    assert (f"The first {run['checked_rows']} rows equalled the serial computation's, bit for "
            "bit") in docs
    assert (f"less than the 1% model error in {run['simplification_smaller']} of the "
            f"{run['samples']} samples") in docs
    assert "MC10K" not in docs


def test_the_quiet_rate_is_the_loop_benchmarks():
    loop = json.loads((ROOT / "benchmarks" / "results" / "loop.json").read_text())
    rate = loop["monte_carlo"]["per_jobs"]["2"]["samples_per_s"]
    docs = _flat((ROOT / "docs" / "studies.md").read_text())
    assert f"measures {rate:.0f} samples per second on 2 quiet processes" in docs
