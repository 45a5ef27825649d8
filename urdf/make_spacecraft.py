"""Generate (and with --check, verify) the spacecraft_7dof and spacecraft_dual_7dof URDFs.

The generator lives in :mod:`ffct.spacecraft` (which also builds the benchmarks'
``spacecraft-<k>x7dof`` family in memory); this script writes its URDFs here.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from ffct.spacecraft import (
    ARM_LENGTHS,
    ARM_MASSES,
    BODY_MASS,
    BODY_SIZE,
    MOUNT_RPY,
    READY_DEG,
    ROBOTS,
    TOOL_OFFSET,
    robot_xml,
)

HERE = Path(__file__).resolve().parent


def generate() -> list[Path]:
    """Write every robot's URDF next to this script."""
    paths = []
    for name, arms in ROBOTS.items():
        path = HERE / f"{name}.urdf"
        path.write_text(robot_xml(name, arms))
        paths.append(path)
    return paths


def check() -> bool:
    """Load the URDFs with Pinocchio (free-flyer root) and print the checks; True if all pass."""
    import pinocchio as pin  # only the check needs it

    ok = True

    def expect(cond: bool, msg: str) -> None:
        nonlocal ok
        print(("  ok   " if cond else "  FAIL ") + msg)
        ok = ok and cond

    # Mount rotation: columns must be (body z, body -y, body x).
    r_mount = pin.rpy.rpyToMatrix(*MOUNT_RPY)
    expect(np.allclose(r_mount, [[0, 0, 1], [0, -1, 0], [1, 0, 0]]), "mount rotation")
    for name, arms in ROBOTS.items():
        n_arms = len(arms)
        path = HERE / f"{name}.urdf"
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        data = model.createData()
        print(f"{name}: nq={model.nq} nv={model.nv}")
        expect(model.nv == 6 + 7 * n_arms and model.nq == 7 + 7 * n_arms, "nq, nv")
        expect(all(j.nq == 1 for j in model.joints[2:]), "every arm joint has nq = 1")
        m_total = sum(model.inertias[i].mass for i in range(1, model.njoints))
        m_expect = BODY_MASS + n_arms * sum(ARM_MASSES)
        expect(abs(m_total - m_expect) < 1e-9, f"total mass {m_total:.3f} kg")
        arm_frac = n_arms * sum(ARM_MASSES) / m_total
        print(f"  arm mass fraction {100 * arm_frac:.2f} %")
        for i in range(1, model.njoints):
            inertia = model.inertias[i]
            eig = np.linalg.eigvalsh(inertia.inertia)
            tri = all(
                eig[a] + eig[b] >= eig[c] - 1e-12 for a, b, c in [(0, 1, 2), (1, 2, 0), (0, 2, 1)]
            )
            expect(
                inertia.mass > 0 and eig[0] > 0 and tri,
                f"{model.names[i]}: m={inertia.mass:g} principal={np.round(eig, 5)}",
            )
        q = pin.neutral(model)
        for prefix, _ in arms:
            for k in range(7):
                iq = model.joints[model.getJointId(f"{prefix}_joint{k + 1}")].idx_q
                q[iq] = math.radians(READY_DEG[k])
                lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
                expect(lo < q[iq] < hi, f"{prefix}_joint{k + 1} ready in limits")
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        tools = {}
        for prefix, _ in arms:
            fid = model.getFrameId(f"{prefix}_tool")
            jac = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            cols = [
                model.joints[model.getJointId(f"{prefix}_joint{k + 1}")].idx_v for k in range(7)
            ]
            j_arm = jac[:, cols]
            sv = np.linalg.svd(j_arm, compute_uv=False)
            rank = np.linalg.matrix_rank(j_arm)
            pos = data.oMf[fid].translation.copy()
            tools[prefix] = data.oMf[fid].copy()  # data.oMf is reused below
            print(
                f"  {prefix}_tool at ready: p = {np.round(pos, 4)} m, "
                f"z axis = {np.round(data.oMf[fid].rotation[:, 2], 4)}"
            )
            print(
                f"  {prefix} J (6x7, LOCAL_WORLD_ALIGNED): singular values "
                f"{np.round(sv, 4)}, cond = {sv[0] / sv[-1]:.3f}"
            )
            expect(rank == 6 and sv[0] / sv[-1] < 20, f"{prefix} Jacobian rank {rank}")
            expect(pos[0] > BODY_SIZE[0] / 2, f"{prefix}_tool in front of the +x face")
        com = pin.centerOfMass(model, data, q)
        print(f"  system COM at ready: {np.round(com, 4)} m")
        if n_arms == 2:
            pl, pr = tools["left"].translation, tools["right"].translation
            sep = np.linalg.norm(pl - pr)
            mirror = np.diag([1.0, -1.0, 1.0])
            print(f"  tool separation {sep:.4f} m")
            expect(0.6 <= sep <= 0.9, "separation in [0.6, 0.9] m")
            expect(np.allclose(mirror @ pl, pr), "tool positions mirror-symmetric in y")
            expect(
                np.allclose(mirror @ tools["left"].rotation @ mirror, tools["right"].rotation),
                "tool orientations mirror-symmetric",
            )
            # A mirrored non-trivial pose: equal pitches, negated rolls.
            rng = np.random.default_rng(0)
            qa = np.deg2rad(rng.uniform(-60, 60, 7))
            qb = qa * np.array([-1, 1, -1, 1, -1, 1, -1])
            q2 = pin.neutral(model)
            for prefix, qq in (("left", qa), ("right", qb)):
                for k in range(7):
                    jid = model.getJointId(f"{prefix}_joint{k + 1}")
                    q2[model.joints[jid].idx_q] = qq[k]
            pin.framesForwardKinematics(model, data, q2)
            pl2 = data.oMf[model.getFrameId("left_tool")].translation
            pr2 = data.oMf[model.getFrameId("right_tool")].translation
            expect(np.allclose(mirror @ pl2, pr2), "mirror rule: equal pitches, negated rolls")
            # Common workspace: each shoulder within reach of the midpoint of the tools.
            mid = (pl + pr) / 2
            reach = sum(ARM_LENGTHS[1:]) + TOOL_OFFSET
            for prefix, xyz in arms:
                shoulder = np.array(xyz) + np.array([ARM_LENGTHS[0], 0, 0])
                d = np.linalg.norm(mid - shoulder)
                expect(
                    d < 0.9 * reach,
                    f"{prefix} shoulder to tool midpoint {d:.3f} m < 0.9 x reach {reach:.2f} m",
                )
    return ok


def main(argv: list[str] | None = None) -> int:
    """Generate the URDFs; with --check also verify them with Pinocchio."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--check", action="store_true", help="verify with Pinocchio")
    args = parser.parse_args(argv)
    for path in generate():
        print(f"wrote {path}")
    if args.check:
        return 0 if check() else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
