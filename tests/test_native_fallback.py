"""Without the compiled step ffct warns one line and runs its numpy/scipy path."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys

import pinocchio
import pytest

from ffct import _native

SNIPPET = """
import ffct, ffct._native, numpy as np
from ffct.controllers import SimplifiedController
from ffct.tasks import endpoint_tasks
robot = ffct.load("planar-two-arm")
c = SimplifiedController(robot, endpoint_tasks(robot))
res = c.compute(ffct.ready_configuration(robot), np.zeros(robot.nv), np.ones(4))
try:
    ffct._native.NativeStep(robot, c.tasks)
except RuntimeError as exc:
    print("refused:", exc)
print("available:", ffct._native.available, "tau finite:", bool(np.isfinite(res.tau).all()))
"""


def test_extension_built() -> None:
    """This machine has a compiler: the install must have built the extension."""
    if os.environ.get(_native.ENV_VARIABLE) == "0":
        pytest.skip("the compiled step is disabled on purpose")
    assert _native.available, _native.reason


def test_disabled_by_environment_warns_one_line() -> None:
    env = {**os.environ, _native.ENV_VARIABLE: "0"}
    env.pop("PYTHONWARNINGS", None)
    out = subprocess.run([sys.executable, "-c", SNIPPET], env=env, capture_output=True,
                         text=True, timeout=120, check=True)
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert lines == ["ffct:0: NativeUnavailableWarning: compiled step unavailable (disabled "
                     "by FFCT_NATIVE=0); using the numpy/scipy path"]
    assert "refused: the compiled step is not available: disabled by FFCT_NATIVE=0" in out.stdout
    assert "available: False tau finite: True" in out.stdout


def test_pin_minor_mismatch_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    build = importlib.import_module("ffct._native_build")
    if not build.BUILT:
        pytest.skip(build.REASON)
    monkeypatch.setattr(pinocchio, "__version__", "3.9.0")
    try:
        with pytest.warns(RuntimeWarning, match="compiled step unavailable"):
            reloaded = importlib.reload(_native)
        assert not reloaded.available
        assert reloaded.reason == (f"it was built against pin {build.PINOCCHIO_VERSION} but "
                                   "pin 3.9.0 is installed; reinstall ffct")
    finally:
        monkeypatch.undo()
        importlib.reload(_native)
    assert _native.available
