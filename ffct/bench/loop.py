"""Speed of the closed loop: compiled, Python, a bare Python loop, MuJoCo; studies; batches.

Every measure here is interleaved with the others it is compared to, round by round, in
one process (the machines are shared and noisy); ratios are formed within a round and
their median reported. Wall times per simulated second of a closed-loop run have the
start-up removed: ``(wall(T2) - wall(T1)) / (T2 - T1)`` for two runs of the same set-up.

- :func:`loop_speed`: the endpoint scenario at the paper's timing (1 kHz RK4 physics,
  60 Hz control) on the compiled loop and on the Python reference loop, against the
  thinnest Python loop of the plant alone (the four ``pin.aba`` calls of an RK4 step,
  and the same with the RK4 stage arithmetic), against MuJoCo's ``mj_step`` loop and
  ``mujoco.rollout`` (RK4 at the same step, the robot compiled from its URDF by
  :func:`ffct.simulation.mujoco_model.compile_robot`), and the forward dynamics' cost
  inside C++ (``pinocchio::aba`` and the loop's own kernel, ``src/native/tree.cpp``).
- :func:`monte_carlo_speed`: samples per second of the closed-loop Monte Carlo
  (:func:`ffct.analysis.closed_loop_mc.closed_loop_monte_carlo`) on 1 and 2 processes.
- :func:`batch_speed`: ``compute_many`` per state against ``compute`` called from
  Python and against the compiled step's own C++ time at the same states.
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["LOOP_COLUMNS", "batch_speed", "loop_speed", "markdown_report",
           "monte_carlo_speed"]


#: The columns of the closed-loop table: key of ``ms_per_simulated_s``, header.
LOOP_COLUMNS = (("compiled", "ffct, compiled loop"), ("python", "ffct, Python loop"),
                ("bare_aba", "bare Python, 4 `pin.aba`"),
                ("bare_rk4", "bare Python RK4"), ("cpp_aba", "`pinocchio::aba` x4 in C++"),
                ("cpp_tree", "ffct's ABA kernel x4 in C++"),
                ("mujoco_rollout", "MuJoCo `rollout`"), ("mujoco_mj_step", "MuJoCo `mj_step`"))
def _load() -> float:
    return os.getloadavg()[0]


def _median(rows: list[dict[str, float]]) -> dict[str, float]:
    return {k: statistics.median(r[k] for r in rows) for k in rows[0]}


def _bare_aba(model: Any, q: np.ndarray, steps: int) -> float:
    """Seconds of ``steps`` x 4 ``pin.aba`` calls (nothing else: the plant's floor)."""
    import pinocchio as pin

    data = model.createData()
    v, tau = np.zeros(model.nv), np.zeros(model.nv)
    world = pin.Convention.WORLD
    t0 = time.perf_counter()
    for _ in range(steps):
        for _ in range(4):
            pin.aba(model, data, q, v, tau, world)
    return time.perf_counter() - t0


def _bare_rk4(model: Any, q: np.ndarray, steps: int, dt: float) -> float:
    """Seconds of ``steps`` classical RK4 steps of the free plant in plain Python.

    The four ``pin.aba`` calls, the stage configurations by ``pin.integrate`` and the
    stage arithmetic in numpy: the least a Python loop that integrates the robot does.
    """
    import pinocchio as pin

    data = model.createData()
    v, tau = np.zeros(model.nv), np.zeros(model.nv)
    world, integrate, aba, h = pin.Convention.WORLD, pin.integrate, pin.aba, dt
    t0 = time.perf_counter()
    for _ in range(steps):
        a1 = aba(model, data, q, v, tau, world)
        v2 = v + 0.5 * h * a1
        a2 = aba(model, data, integrate(model, q, 0.5 * h * v), v2, tau, world)
        v3 = v + 0.5 * h * a2
        a3 = aba(model, data, integrate(model, q, 0.5 * h * v2), v3, tau, world)
        v4 = v + h * a3
        a4 = aba(model, data, integrate(model, q, h * v3), v4, tau, world)
        q = integrate(model, q, h / 6.0 * (v + 2.0 * (v2 + v3) + v4))
        v = v + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4)
    return time.perf_counter() - t0


def loop_speed(robot: str = "spacecraft-dual-7dof", controller: str = "simplified",
               rounds: int = 5, short: float = 1.0, long: float = 6.0,
               mujoco: bool = True) -> dict[str, object]:
    """Wall time per simulated second of the closed loop and of its baselines [ms].

    Args:
        robot: A catalog robot (the endpoint scenario's).
        controller: The controller name.
        rounds: Interleaved rounds (medians reported).
        short: The shorter run of a pair [s] (start-up removed by the difference).
        long: The longer run [s]; the Python reference runs a fifth as long.
        mujoco: Time MuJoCo's loops too (the ``mujoco`` extra).

    Returns:
        ``{"robot", "controller", "physics_rate_hz", "control_rate_hz", "rounds",
        "ms_per_simulated_s": {name: median}, "ratios": {name: median},
        "per_round": [...], "load_average": [before, after], "notes": [...]}``.
    """
    from ffct import _native
    from ffct.simulation.imperfections import Imperfections
    from ffct.simulation.scenarios import scenario
    from ffct.simulation.scenarios.paper import paper_pd
    from ffct.simulation.simulator import SimulationSettings, Simulator

    setup = scenario("endpoint").build(robot, controller, Imperfections(), paper_pd())
    plant_model = setup.plant.robot.model
    base = SimulationSettings(1.0, 1000.0, 60.0, "rk4")
    dt, steps = base.physics_dt, int(round(1.0 / base.physics_dt))

    def per_second(backend: str, t1: float, t2: float) -> float:
        walls = []
        for duration in (t1, t2):
            sim = Simulator(setup.plant, setup.tracker.step, setup.monitors, backend=backend)
            t0 = time.perf_counter()
            sim.run(setup.q0, setup.v0, SimulationSettings(duration, 1000.0, 60.0, "rk4"))
            walls.append(time.perf_counter() - t0)
        return (walls[1] - walls[0]) / (t2 - t1)

    roll: Callable[[], float] | None = None
    stepper: Callable[[], float] | None = None
    notes = []
    if mujoco:
        try:
            roll, stepper, note = _mujoco_timers(setup.plant.robot, setup.q0, setup.v0, dt, steps)
            notes.append(note)
        except ImportError as exc:
            notes.append(f"MuJoCo not timed: {exc}")
    per_second("auto", short / 10, short / 5)  # warm: the compiled loop's first-use costs
    per_second("python", short / 10, short / 5)
    rows = []
    load0 = _load()
    q0 = np.asarray(setup.q0, float)
    zero = np.zeros(plant_model.nv)
    for _ in range(rounds):
        row = {"compiled": per_second("auto", short, long),
               "python": per_second("python", short / 5, long / 5),
               "bare_aba": _bare_aba(plant_model, q0, steps),
               "bare_rk4": _bare_rk4(plant_model, q0, steps, dt)}
        if _native.available:  # the forward dynamics alone, inside C++ (4 per physics step)
            row["cpp_aba"] = 4 * steps * _native._ext.time_forward_dynamics(
                plant_model, q0, zero, zero, 4 * steps, False)
            row["cpp_tree"] = 4 * steps * _native._ext.time_forward_dynamics(
                plant_model, q0, zero, zero, 4 * steps, True)
        if roll is not None and stepper is not None:
            row["mujoco_rollout"] = roll()
            row["mujoco_mj_step"] = stepper()
        row = {k: 1e3 * x for k, x in row.items()}  # ms per simulated second
        ratios = {"compiled/bare_aba": row["compiled"] / row["bare_aba"],
                  "compiled/bare_rk4": row["compiled"] / row["bare_rk4"],
                  "python/compiled": row["python"] / row["compiled"]}
        if "mujoco_rollout" in row:
            ratios["compiled/mujoco_rollout"] = row["compiled"] / row["mujoco_rollout"]
            ratios["compiled/mujoco_mj_step"] = row["compiled"] / row["mujoco_mj_step"]
        if "cpp_tree" in row:
            ratios["cpp_tree/cpp_aba"] = row["cpp_tree"] / row["cpp_aba"]
        rows.append({"ms": row, "ratios": ratios})
    return {"robot": robot, "controller": controller, "physics_rate_hz": base.physics_rate,
            "physics_step_s": dt, "control_rate_hz": base.control_rate, "integrator": "rk4",
            "rounds": rounds, "runs_s": [short, long],
            "ms_per_simulated_s": _median([r["ms"] for r in rows]),
            "ratios": _median([r["ratios"] for r in rows]), "per_round": rows,
            "load_average": [load0, _load()], "notes": notes}


def _mujoco_timers(robot: Any, q0: np.ndarray, v0: np.ndarray, dt: float, steps: int
                   ) -> tuple[Callable[[], float], Callable[[], float], str]:
    """Timers of one simulated second in MuJoCo: ``rollout`` and a Python ``mj_step`` loop."""
    from ffct.simulation.mujoco_model import compile_robot, import_mujoco

    mujoco = import_mujoco("the MuJoCo baseline")
    import mujoco.rollout as rollout

    built = compile_robot(robot, timestep=dt)
    model = built.model
    data = mujoco.MjData(model)
    qpos, qvel = built.state.to_mujoco(q0, v0)[:2]
    kind = mujoco.mjtState.mjSTATE_FULLPHYSICS

    def reset() -> np.ndarray:
        mujoco.mj_resetData(model, data)
        data.qpos[:], data.qvel[:] = qpos, qvel
        state = np.empty(mujoco.mj_stateSize(model, kind))
        mujoco.mj_getState(model, data, state, kind)
        return state

    def roll() -> float:
        state = reset()
        t0 = time.perf_counter()
        rollout.rollout(model, data, state[None], nstep=steps)
        return time.perf_counter() - t0

    def stepper() -> float:
        reset()
        step = mujoco.mj_step
        t0 = time.perf_counter()
        for _ in range(steps):
            step(model, data)
        return time.perf_counter() - t0

    note = (f"MuJoCo {mujoco.__version__}: {built.source}, RK4 at {dt:.6g} s, "
            "no contacts, no actuators")
    return roll, stepper, note


def monte_carlo_speed(samples: int = 40, jobs: tuple[int, ...] = (1, 2),
                      robot: str = "planar-two-arm", rounds: int = 1) -> dict[str, object]:
    """Samples per second of the closed-loop Monte Carlo on each number of processes.

    Returns:
        ``{"samples", "robot", "per_jobs": {jobs: {"wall_s", "cpu_s", "samples_per_s",
        "projected_1000_s", "cpu_per_sample_s"}}, "load_average": [...]}``: the CPU time
        (this process and its worker processes) tells how far a shared machine's load
        stretched the wall time.
    """
    from ffct.analysis.closed_loop_mc import closed_loop_monte_carlo

    out: dict[str, dict[str, float]] = {}
    load0 = _load()
    closed_loop_monte_carlo(robot, 2, chunk_size=1)  # warm: the modules and the caches
    for n in jobs:
        walls, cpus = [], []
        for _ in range(rounds):
            c0, t0 = os.times(), time.perf_counter()
            closed_loop_monte_carlo(robot, samples, executor=n,
                                    chunk_size=max(1, samples // (4 * n)))
            walls.append(time.perf_counter() - t0)
            c1 = os.times()  # this process and its finished worker processes
            cpus.append(sum(getattr(c1, f) - getattr(c0, f) for f in
                            ("user", "system", "children_user", "children_system")))
        wall, cpu = statistics.median(walls), statistics.median(cpus)
        out[str(n)] = {"wall_s": wall, "cpu_s": cpu, "samples_per_s": samples / wall,
                       "projected_1000_s": 1000.0 * wall / samples,
                       "cpu_per_sample_s": cpu / samples}
    return {"samples": samples, "robot": robot, "duration_s": 5.0, "runs_per_sample": 3,
            "per_jobs": out, "load_average": [load0, _load()]}


def batch_speed(robot: str = "spacecraft-dual-7dof", controller: str = "simplified",
                n: int = 2000, rounds: int = 5) -> dict[str, object]:
    """``compute_many`` per state [us] against ``compute`` and the compiled step in C++.

    The states are the scenario's start perturbed at random (joint offsets 0.05 rad,
    velocities 0.1); ``cpp_step`` is the compiled step's own C++ time
    (``NativeStep.time_compute``) averaged over a hundred of the same states.
    """
    import pinocchio as pin

    from ffct.simulation.imperfections import Imperfections
    from ffct.simulation.scenarios import scenario
    from ffct.simulation.scenarios.paper import paper_pd

    setup = scenario("endpoint").build(robot, controller, Imperfections(), paper_pd())
    c = setup.controller
    rng = np.random.default_rng(0)
    qs = np.array([pin.integrate(c.model, setup.q0, 0.05 * rng.standard_normal(c.nv))
                   for _ in range(n)])
    vs, a = 0.1 * rng.standard_normal((n, c.nv)), rng.standard_normal((n, c.task_dim))
    step = c._step.__self__ if c._step is not None else None
    rows = []
    load0 = _load()
    for _ in range(rounds):
        t0 = time.perf_counter()
        c.compute_many(qs, vs, a)
        many = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        c.compute_many(qs, vs, a, threads=2)
        many2 = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        for i in range(n):
            c.compute(qs[i], vs[i], a[i])
        one = (time.perf_counter() - t0) / n
        row = {"compute_many": 1e6 * many, "compute_many_2_threads": 1e6 * many2,
               "compute": 1e6 * one}
        if step is not None:
            idx = range(0, n, max(1, n // 100))
            row["cpp_step"] = 1e6 * statistics.mean(
                step.time_compute(qs[i], vs[i], a[i], None, 20) for i in idx)
        rows.append(row)
    med = _median(rows)
    ratios = {"compute/compute_many": med["compute"] / med["compute_many"]}
    if "cpp_step" in med:
        ratios["compute_many/cpp_step"] = med["compute_many"] / med["cpp_step"]
    return {"robot": robot, "controller": controller, "states": n, "rounds": rounds,
            "us_per_state": med, "ratios": ratios, "per_round": rows,
            "load_average": [load0, _load()]}


def _fmt(x: float, digits: int = 2) -> str:
    return f"{x:.{digits}f}"


def markdown_report(results: dict[str, Any]) -> str:
    """The docs' tables of a ``loop.json`` (``benchmarks/bench_loop.py``'s results).

    One table of wall time per simulated second [ms] and the ratios the issue's targets
    are stated in, per robot; the Monte Carlo's samples per second; and
    ``compute_many`` per state; every number is the JSON's, rounded.
    """
    machine = results.get("machine", {})
    date = str(machine.get("date", "?"))[:10]
    lines = [f"Measured {date} ({results.get('mode', '?')} run of `benchmarks/bench_loop.py`, "
             "`benchmarks/results/loop.json`), ms of wall time per simulated second, start-up "
             "removed, median of the interleaved rounds; ratios formed within a round:", ""]
    present = [(k, h) for k, h in LOOP_COLUMNS
               if any(k in loop["ms_per_simulated_s"] for loop in results["loops"])]
    lines.append("| robot | controller | load | " + " | ".join(h for _, h in present)
                 + " | compiled / bare `pin.aba` | compiled / MuJoCo `rollout` |")
    lines.append("|---" * (5 + len(present)) + "|")
    for loop in results["loops"]:
        ms, ratios = loop["ms_per_simulated_s"], loop["ratios"]
        cells = [_fmt(ms[k]) if k in ms else "-" for k, _ in present]
        roll = ratios.get("compiled/mujoco_rollout")
        load = loop["load_average"]
        lines.append(f"| {loop['robot']} | {loop['controller']} | {load[0]:.1f}-{load[1]:.1f} | "
                     + " | ".join(cells)
                     + f" | {_fmt(ratios['compiled/bare_aba'])} | "
                     + ("-" if roll is None else _fmt(roll)) + " |")
    mc = results["monte_carlo"]
    lines += ["", f"The closed-loop Monte Carlo ({mc['robot']}, {mc['runs_per_sample']} runs "
              f"of {mc['duration_s']:g} s per sample, {mc['samples']} samples timed, load "
              f"{mc['load_average'][0]:.1f}-{mc['load_average'][1]:.1f}):", "",
              "| processes | samples per second | 1000 samples (projected) | CPU per sample |",
              "|---|---|---|---|"]
    for jobs, row in mc["per_jobs"].items():
        lines.append(f"| {jobs} | {row['samples_per_s']:.1f} | {row['projected_1000_s']:.0f} s "
                     f"| {1e3 * row['cpu_per_sample_s']:.0f} ms |")
    batch = results["batch"]
    us, br = batch["us_per_state"], batch["ratios"]
    lines += ["", f"`compute_many` on {batch['states']} states of {batch['robot']} "
              f"({batch['controller']}), us per state:", "",
              "| `compute` from Python | `compute_many` | `compute_many`, 2 threads | "
              "the compiled step in C++ | `compute_many` / C++ step |", "|---|---|---|---|---|",
              f"| {_fmt(us['compute'])} | {_fmt(us['compute_many'])} | "
              f"{_fmt(us['compute_many_2_threads'])} | "
              + (f"{_fmt(us['cpp_step'])} | {_fmt(br['compute_many/cpp_step'])} |"
                 if "cpp_step" in us else "- | - |")]
    return "\n".join(lines)
