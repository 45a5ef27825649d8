"""Integrator speed: the endpoint scenario (10 simulated s, 1 kHz) per fourth-order integrator.

Compares, interleaved in one process (these machines are shared and noisy):

- ``cf4``: :class:`ffct.simulation.integrators.CommutatorFree4`, the default;
- ``rkmk4``: :class:`ffct.simulation.integrators.RKMK4` (numpy + LAPACK);
- ``rkmk4-numba``: the numba-compiled RKMK4 that ffct used before, reproduced below,
  measured only when numba is installed (it is no longer a dependency).

Each round runs every integrator once per case in turn; the JSON keeps every wall
and CPU time, their medians and the wall-time ratios to ``rkmk4-numba`` per round (CPU
time, the process's own, is the steadier figure when other jobs share the cores).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.bench import write_json
from ffct.simulation import simulator
from ffct.simulation.integrators import INTEGRATORS, RKMK4, CommutatorFree4
from ffct.simulation.scenarios import run_scenario
from ffct.simulation.simulator import SimulationSettings

CASES = [("endpoint", "planar-two-arm", "simplified"),
         ("endpoint", "spacecraft-dual-7dof", "simplified")]


def _numba_rkmk4() -> type | None:
    """The numba RKMK4 of ffct 0.1 (before numba was dropped), or None without numba."""
    try:
        from numba import njit
    except ImportError:
        return None

    @njit(cache=True, nogil=True)
    def dexp_inverse(jac: np.ndarray, w: np.ndarray, nb: int, out: np.ndarray) -> None:
        n = w.shape[0]
        for i in range(nb, n):
            out[i] = w[i]
        if nb == 0:
            return
        a = np.empty((nb, nb))
        b = np.empty(nb)
        for i in range(nb):
            b[i] = w[i]
            for j in range(nb):
                a[i, j] = jac[i, j]
        for k in range(nb):
            p = k
            for i in range(k + 1, nb):
                if abs(a[i, k]) > abs(a[p, k]):
                    p = i
            if p != k:
                for j in range(nb):
                    a[k, j], a[p, j] = a[p, j], a[k, j]
                b[k], b[p] = b[p], b[k]
            for i in range(k + 1, nb):
                f = a[i, k] / a[k, k]
                for j in range(k, nb):
                    a[i, j] -= f * a[k, j]
                b[i] -= f * b[k]
        for i in range(nb - 1, -1, -1):
            s = b[i]
            for j in range(i + 1, nb):
                s -= a[i, j] * out[j]
            out[i] = s / a[i, i]

    @njit(cache=True, nogil=True)
    def first_stage(h: float, v: np.ndarray, a: np.ndarray, theta: np.ndarray,
                    v_next: np.ndarray) -> None:
        for i in range(v.shape[0]):
            theta[i] = h * v[i]
            v_next[i] = v[i] + h * a[i]

    @njit(cache=True, nogil=True)
    def mid_stage(jac: np.ndarray, nb: int, v_stage: np.ndarray, h: float, v: np.ndarray,
                  a: np.ndarray, k: np.ndarray, theta: np.ndarray, v_next: np.ndarray) -> None:
        dexp_inverse(jac, v_stage, nb, k)
        for i in range(v.shape[0]):
            theta[i] = h * k[i]
            v_next[i] = v[i] + h * a[i]

    @njit(cache=True, nogil=True)
    def last_stage(jac: np.ndarray, nb: int, v4: np.ndarray, dt: float, v: np.ndarray,
                   k2: np.ndarray, k3: np.ndarray, k4: np.ndarray, a1: np.ndarray,
                   a2: np.ndarray, a3: np.ndarray, a4: np.ndarray, theta: np.ndarray,
                   v_new: np.ndarray) -> None:
        dexp_inverse(jac, v4, nb, k4)
        c = dt / 6.0
        for i in range(v.shape[0]):
            theta[i] = c * (v[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
            v_new[i] = v[i] + c * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])

    class NumbaRKMK4:
        """The former numba-compiled RKMK4 (same stages as :class:`RKMK4`)."""

        order = 4

        def __init__(self, model: pin.Model, body_nv: int) -> None:
            self.model, self.nb = model, body_nv
            nv = model.nv
            self._th = np.empty(nv)
            self._vs = [np.empty(nv) for _ in range(3)]
            self._ks = [np.empty(nv) for _ in range(3)]
            self._no_jac = np.zeros((0, 0))

        def _jac(self, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
            if self.nb:
                return pin.dIntegrate(self.model, q, theta, pin.ArgumentPosition.ARG1)
            return self._no_jac

        def step(self, dynamics, q, v, dt):  # noqa: ANN001, ANN201, D102
            model, integrate, nb = self.model, pin.integrate, self.nb
            th, (v2, v3, v4), (k2, k3, k4) = self._th, self._vs, self._ks
            half = 0.5 * dt
            a1 = dynamics(q, v)
            first_stage(half, v, a1, th, v2)
            a2 = dynamics(integrate(model, q, th), v2)
            mid_stage(self._jac(q, th), nb, v2, half, v, a2, k2, th, v3)
            a3 = dynamics(integrate(model, q, th), v3)
            mid_stage(self._jac(q, th), nb, v3, dt, v, a3, k3, th, v4)
            a4 = dynamics(integrate(model, q, th), v4)
            v_new = np.empty(v.shape[0])
            last_stage(self._jac(q, th), nb, v4, dt, v, k2, k3, k4, a1, a2, a3, a4, th, v_new)
            return integrate(model, q, th), v_new

    return NumbaRKMK4


def main(argv: list[str] | None = None) -> int:
    """Run the cases, integrators interleaved; print and save medians and ratios."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" /
                                             "integrator.json"))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args(argv)
    variants: dict[str, type] = {"cf4": CommutatorFree4, "rkmk4": RKMK4}
    legacy = _numba_rkmk4()
    if legacy is not None:
        variants["rkmk4-numba"] = legacy
    settings = SimulationSettings(args.duration, 1000.0, 60.0, "rk4")
    table = simulator.INTEGRATORS
    default = INTEGRATORS["rk4"]
    rows = []
    try:
        for scenario, robot, controller in CASES:
            walls: dict[str, list[float]] = {name: [] for name in variants}
            cpus: dict[str, list[float]] = {name: [] for name in variants}
            finals: dict[str, np.ndarray] = {}
            for cls in variants.values():  # warm up (numba compiles here)
                table["rk4"] = cls
                run_scenario(scenario, robot, controller, 0.2, settings=settings)
            for i in range(args.repeats):
                print(f"  {robot} round {i + 1}/{args.repeats}", file=sys.stderr, end="\r",
                      flush=True)
                for name, cls in variants.items():
                    table["rk4"] = cls
                    cpu0 = time.process_time()
                    res = run_scenario(scenario, robot, controller, args.duration,
                                       settings=settings)
                    cpus[name].append(time.process_time() - cpu0)
                    walls[name].append(res.metrics.wall_time)
                    finals[name] = res.log.q[-1]
            med = {name: statistics.median(w) for name, w in walls.items()}
            cpu = {name: statistics.median(c) for name, c in cpus.items()}
            ref = "rkmk4-numba" if legacy is not None else "rkmk4"
            model = res.setup.plant.robot.model
            row = {"scenario": scenario, "robot": robot, "controller": controller,
                   "duration_s": args.duration, "physics_step_s": settings.physics_dt,
                   "wall_s": walls, "median_wall_s": med, "cpu_s": cpus,
                   "median_cpu_s": cpu,
                   "ratio_to_" + ref: {n: [a / b for a, b in zip(walls[n], walls[ref],
                                                                  strict=True)]
                                       for n in variants},
                   "final_state_difference_to_" + ref: {
                       n: float(np.abs(pin.difference(model, finals[ref], finals[n])).max())
                       for n in variants}}
            rows.append(row)
            print(f"{robot:22s} " + "  ".join(
                f"{n} {cpu[n]:.3f} s cpu ({cpu[n] / cpu[ref]:.2f}x)" for n in variants))
    finally:
        table["rk4"] = default
    path = write_json(args.out, {"benchmark": "integrator", "rows": rows})
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
