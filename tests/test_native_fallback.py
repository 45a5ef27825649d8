"""Without the compiled step ffct warns one line and runs its numpy/scipy path."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

import pinocchio
import pytest

from ffct import _native

SNIPPET = """
import sys, ffct, numpy as np
from ffct.controllers import SimplifiedController
from ffct.tasks import endpoint_tasks
robot = ffct.load("planar-two-arm")
assert "ffct._native" not in sys.modules  # loaded by the first controller
c = SimplifiedController(robot, endpoint_tasks(robot))
res = c.compute(ffct.ready_configuration(robot), np.zeros(robot.nv), np.ones(4))
try:
    SimplifiedController(robot, endpoint_tasks(robot), backend="native")
except ffct.TaskError as exc:
    print("refused:", exc)
print("backend:", c.backend, "available:", ffct._native.available,
      "tau finite:", bool(np.isfinite(res.tau).all()))
"""

#: Controller physics tests that run again with the compiled step disabled, so that
#: ``make test`` exercises the Python path as a compiler-less install runs it.
PHYSICS = ["tests/test_controllers.py", "tests/test_core_tasks.py::"
           "test_relative_pose_full_order_is_exact_on_the_plant",
           "tests/test_cooperative.py::test_full_order_gives_the_desired_object_acceleration"]


def _env(**extra: str) -> dict[str, str]:
    env = {**os.environ, **extra}
    env.pop("PYTHONWARNINGS", None)
    return env


def test_extension_built() -> None:
    """This machine has a compiler: the install must have built the extension."""
    if os.environ.get(_native.ENV_VARIABLE) == "0":
        pytest.skip("the compiled step is disabled on purpose")
    assert _native.available, _native.reason


def test_disabled_by_environment_warns_one_line() -> None:
    out = subprocess.run([sys.executable, "-c", SNIPPET], env=_env(FFCT_NATIVE="0"),
                         capture_output=True, text=True, timeout=120, check=True)
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert lines == ["ffct:0: NativeUnavailableWarning: compiled step unavailable (disabled "
                     "by FFCT_NATIVE=0); using the numpy/scipy path"]
    assert ("refused: simplified controller: backend='native' is not possible: the compiled "
            "step is not available: disabled by FFCT_NATIVE=0; use backend='auto' or "
            "'python'") in out.stdout
    assert "backend: python available: False tau finite: True" in out.stdout


def test_physics_on_the_python_path() -> None:
    """The controller physics tests pass on the Python reference alone."""
    root = Path(__file__).resolve().parent.parent
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                          "-W", "ignore::RuntimeWarning", *PHYSICS], cwd=root,
                         env=_env(FFCT_NATIVE="0"), capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stdout[-3000:]
    assert " passed" in out.stdout.splitlines()[-1]


def test_pin_minor_mismatch_falls_back(monkeypatch: pytest.MonkeyPatch) -> None:
    build = importlib.import_module("ffct._native_build")
    if not build.BUILT:
        pytest.skip(build.REASON)
    monkeypatch.setattr(pinocchio, "__version__", "3.9.0")
    monkeypatch.delenv(_native.ENV_VARIABLE, raising=False)  # the version decides, not it
    try:
        with pytest.warns(RuntimeWarning, match="compiled step unavailable"):
            reloaded = importlib.reload(_native)
        assert not reloaded.available
        assert reloaded.reason == (f"it was built against pin {build.PINOCCHIO_VERSION} but "
                                   "pin 3.9.0 is installed; reinstall ffct")
    finally:
        monkeypatch.undo()
        importlib.reload(_native)
    assert _native.available == (os.environ.get(_native.ENV_VARIABLE) != "0")
