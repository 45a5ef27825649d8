"""Shared fixtures: catalog robots are loaded once per session (they are immutable)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

import ffct

settings.register_profile("ci", max_examples=25, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=25, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture(scope="session")
def planar() -> ffct.Robot:
    return ffct.load("planar-two-arm")


@pytest.fixture(scope="session")
def sc7() -> ffct.Robot:
    return ffct.load("spacecraft-7dof")


@pytest.fixture(scope="session")
def dual() -> ffct.Robot:
    return ffct.load("spacecraft-dual-7dof")


@pytest.fixture
def write(tmp_path):
    """``write(text, name="robot.urdf") -> Path``: a file of the test's temporary folder."""
    def _write(text: str, name: str = "robot.urdf") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path
    return _write


@pytest.fixture(scope="session")
def fast_report(tmp_path_factory) -> tuple[Path, str]:
    """``ffct reproduce --fast`` built once: its folder and ``report.md``'s text."""
    from ffct.cli import main

    out = tmp_path_factory.mktemp("repro")
    assert main(["reproduce", "--out", str(out), "--fast"]) == 0
    return out, (out / "report.md").read_text(encoding="utf-8")
