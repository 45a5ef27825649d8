"""The Lie group integrators: order, agreement, conservation, and no JIT dependency."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pinocchio as pin
import pytest
from test_simulation import free_run

import ffct
from ffct.simulation import integrators as integrators_module
from ffct.simulation.integrators import INTEGRATORS, RKMK4, CommutatorFree4


def tumble(robot, integrator, dt, duration):
    """``test_simulation.free_run``'s tumble: (q, v, final momentum, initial momentum)."""
    plant, q, v, h0 = free_run(robot, integrator, dt, duration)
    return q, v, plant.momentum(q, v), h0


@pytest.mark.parametrize("name", ["spacecraft-7dof", "planar-two-arm"])
def test_commutator_free_method_converges_with_fourth_order(name):
    robot = ffct.load(name)
    ref, *_ = tumble(robot, CommutatorFree4, 1e-3 / 8, 0.5)
    errors = [np.abs(pin.difference(robot.model, ref, tumble(robot, CommutatorFree4, dt,
                                                             0.5)[0])).max()
              for dt in (2e-2, 1e-2, 5e-3)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 3.8) & (orders < 4.2)), (errors, orders)


@pytest.mark.parametrize("name", ["spacecraft-dual-7dof", "planar-two-arm"])
def test_commutator_free_and_munthe_kaas_agree_and_conserve_momentum(name):
    """Two different fourth-order methods: the same trajectory to O(dt^4)."""
    robot = ffct.load(name)
    q_cf, v_cf, h_cf, h0 = tumble(robot, CommutatorFree4, 1e-3, 2.0)
    q_mk, v_mk, h_mk, _ = tumble(robot, RKMK4, 1e-3, 2.0)
    assert np.abs(pin.difference(robot.model, q_mk, q_cf)).max() < 1e-10
    assert np.abs(v_cf - v_mk).max() < 1e-9
    scale = np.abs(h0).max()
    assert scale > 1.0  # the arms really flail
    for h in (h_cf, h_mk):
        assert np.abs(h - h0).max() < 1e-10 * scale


def test_the_default_is_the_commutator_free_method():
    assert INTEGRATORS["rk4"] is CommutatorFree4
    assert INTEGRATORS["rkmk4"] is RKMK4
    assert CommutatorFree4.order == RKMK4.order == 4


def test_the_integrators_need_no_jit():
    """The module loads and steps with numba made unimportable."""
    code = textwrap.dedent(f"""
        import importlib.abc, importlib.util, sys
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name == "numba" or name.startswith("numba."):
                    raise ImportError("numba is blocked")
        sys.meta_path.insert(0, Block())
        spec = importlib.util.spec_from_file_location("integrators",
                                                      {integrators_module.__file__!r})
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        import numpy as np, pinocchio as pin
        model = pin.Model()
        model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "body")
        model.appendBodyToJoint(1, pin.Inertia.FromBox(2.0, 0.3, 0.2, 0.1), pin.SE3.Identity())
        data = model.createData()
        q, v = pin.neutral(model), np.array([0.1, 0.0, 0.0, 0.3, 0.5, 0.2])
        f = lambda qs, vs: pin.aba(model, data, qs, vs, np.zeros(6))
        for cls in (mod.CommutatorFree4, mod.RKMK4):
            cls(model, 6).step(f, q, v, 1e-3)
        print("numba" in sys.modules)
        """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
