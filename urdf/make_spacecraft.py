"""Generate (and with --check, verify) the spacecraft_7dof and spacecraft_dual_7dof URDFs."""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

# --- Spacecraft bus ------------------------------------------------------------------
# A box-shaped servicing-spacecraft bus. Its inertia is that of a uniform box of the
# same mass and size, taken about the (deliberately offset) centre of mass: the
# offset stands for an asymmetric interior (propellant tank, avionics) and keeps
# code from assuming the COM sits at the body-frame origin. y_com = 0 keeps the
# dual-arm robot mirror-symmetric about the body x-z plane.
BODY_SIZE = (1.2, 1.2, 1.0)  # [m] x, y, z
BODY_MASS = 400.0  # [kg]
BODY_COM = (0.02, 0.0, -0.03)  # [m] in the body frame

# --- 7-DoF S-R-S arm (iiwa-like), one entry per link i = 1..7 --------------------------
# Link i starts at joint i and extends along its own +z; joint i+1 sits at its far end.
# All link frames are aligned at q = 0 (arm straight out along the mount's +z).
ARM_AXES = ("z", "y", "z", "y", "z", "y", "z")
ARM_LENGTHS = (0.25, 0.25, 0.25, 0.25, 0.25, 0.10, 0.10)  # [m]
ARM_RADII = (0.07, 0.07, 0.06, 0.06, 0.05, 0.045, 0.04)  # [m] solid cylinders
ARM_MASSES = (5.0, 5.0, 4.0, 4.0, 3.0, 2.0, 1.0)  # [kg]
ARM_LIMITS_DEG = (170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 170.0)  # [deg] symmetric
ARM_EFFORT = (100.0, 100.0, 80.0, 80.0, 50.0, 30.0, 20.0)  # [N m]
ARM_VELOCITY = (1.5, 1.5, 1.75, 1.75, 2.25, 2.5, 2.5)  # [rad/s]
TOOL_OFFSET = 0.10  # [m] tool point beyond the flange (end of link 7), along link-7 z

# --- Mounting on the +x face ---------------------------------------------------------
# Joint-1 axis (mount z) points out of the +x face; mount y = body -y, so mount x =
# body +z and positive pitch (joints 2, 4, 6) tilts the arm up, in the body x-z plane.
# With the same mount rotation for both arms, the mirror image (about the body x-z
# plane) of a pose has equal pitch angles and negated roll angles (joints 1, 3, 5, 7).
MOUNT_RPY = (math.pi, -math.pi / 2, 0.0)  # URDF rpy of columns (z, -y, x); checked
SINGLE_MOUNT_XYZ = (BODY_SIZE[0] / 2, 0.0, 0.0)  # [m]
DUAL_MOUNT_Y = 0.40  # [m] left at +y, right at -y

# Ready configuration [deg], the same for every arm (rolls 0, so it is its own mirror).
READY_DEG = (0.0, 45.0, 0.0, -90.0, 0.0, 45.0, 0.0)


@dataclass(frozen=True)
class LinkInertial:
    """Mass properties of one link, about its COM, in its link frame."""

    name: str
    mass: float  # [kg]
    com: tuple[float, float, float]  # [m]
    inertia: tuple[float, float, float]  # [kg m^2] ixx, iyy, izz (principal, diagonal)


def box_inertia(m: float, a: float, b: float, c: float) -> tuple[float, float, float]:
    """Principal moments of a uniform box (edges a, b, c along x, y, z) about its COM."""
    return (m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12)


def cylinder_inertia(m: float, r: float, h: float) -> tuple[float, float, float]:
    """Principal moments of a uniform solid cylinder (axis z, radius r, length h)."""
    i_xy = m * (3 * r * r + h * h) / 12
    return (i_xy, i_xy, m * r * r / 2)


def _f(x: float) -> str:
    return f"{x:.15g}" if abs(x) > 1e-15 else "0"


def _v(xs: tuple[float, ...] | list[float]) -> str:
    return " ".join(_f(x) for x in xs)


def _inertial(li: LinkInertial, ind: str) -> str:
    ixx, iyy, izz = li.inertia
    return (
        f"{ind}<inertial>\n"
        f'{ind}  <origin xyz="{_v(li.com)}" rpy="0 0 0"/>\n'
        f'{ind}  <mass value="{_f(li.mass)}"/>\n'
        f'{ind}  <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" '
        f'izz="{_f(izz)}"/>\n'
        f"{ind}</inertial>\n"
    )


def _shape(kind: str, xyz: tuple[float, ...], geom: str, material: str, ind: str) -> str:
    mat = f'{ind}  <material name="{material}"/>\n' if kind == "visual" else ""
    return (
        f"{ind}<{kind}>\n"
        f'{ind}  <origin xyz="{_v(xyz)}" rpy="0 0 0"/>\n'
        f"{ind}  <geometry>{geom}</geometry>\n"
        f"{mat}"
        f"{ind}</{kind}>\n"
    )


def body_inertial() -> LinkInertial:
    """The bus's mass properties."""
    return LinkInertial("body", BODY_MASS, BODY_COM, box_inertia(BODY_MASS, *BODY_SIZE))


def arm_inertials(prefix: str) -> list[LinkInertial]:
    """Mass properties of the seven arm links."""
    return [
        LinkInertial(
            f"{prefix}_link{i + 1}",
            ARM_MASSES[i],
            (0.0, 0.0, ARM_LENGTHS[i] / 2),
            cylinder_inertia(ARM_MASSES[i], ARM_RADII[i], ARM_LENGTHS[i]),
        )
        for i in range(7)
    ]


def body_xml() -> str:
    """The root link `body`."""
    geom = f'<box size="{_v(BODY_SIZE)}"/>'
    ind = "    "
    return (
        '  <link name="body">\n'
        + _inertial(body_inertial(), ind)
        + _shape("visual", (0, 0, 0), geom, "bus_gold", ind)
        + _shape("collision", (0, 0, 0), geom, "", ind)
        + "  </link>\n"
    )


def arm_xml(prefix: str, mount_xyz: tuple[float, float, float]) -> str:
    """Seven revolute joints and links plus the fixed tool frame, hung on `body`."""
    axis = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}
    out = [f"  <!-- '{prefix}' arm: 7-DoF S-R-S, mounted at {_v(mount_xyz)} on body -->\n"]
    ind = "    "
    parent = "body"
    for i, li in enumerate(arm_inertials(prefix)):
        n = i + 1
        if i == 0:
            origin = f'<origin xyz="{_v(mount_xyz)}" rpy="{_v(MOUNT_RPY)}"/>'
        else:
            origin = f'<origin xyz="0 0 {_f(ARM_LENGTHS[i - 1])}" rpy="0 0 0"/>'
        lim = math.radians(ARM_LIMITS_DEG[i])
        out.append(
            f'  <joint name="{prefix}_joint{n}" type="revolute">\n'
            f'    <parent link="{parent}"/>\n'
            f'    <child link="{li.name}"/>\n'
            f"    {origin}\n"
            f'    <axis xyz="{axis[ARM_AXES[i]]}"/>\n'
            f'    <limit lower="{_f(-lim)}" upper="{_f(lim)}" effort="{_f(ARM_EFFORT[i])}" '
            f'velocity="{_f(ARM_VELOCITY[i])}"/>\n'
            "  </joint>\n"
        )
        geom = f'<cylinder radius="{_f(ARM_RADII[i])}" length="{_f(ARM_LENGTHS[i])}"/>'
        out.append(
            f'  <link name="{li.name}">\n'
            + _inertial(li, ind)
            + _shape("visual", li.com, geom, "arm_grey", ind)
            + _shape("collision", li.com, geom, "", ind)
            + "  </link>\n"
        )
        parent = li.name
    out.append(
        f'  <joint name="{prefix}_tool_joint" type="fixed">\n'
        f'    <parent link="{parent}"/>\n'
        f'    <child link="{prefix}_tool"/>\n'
        f'    <origin xyz="0 0 {_f(ARM_LENGTHS[-1] + TOOL_OFFSET)}" rpy="0 0 0"/>\n'
        "  </joint>\n"
        f'  <link name="{prefix}_tool"/>\n'
    )
    return "".join(out)


def robot_xml(name: str, arms: list[tuple[str, tuple[float, float, float]]]) -> str:
    """A complete URDF document."""
    header = (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by urdf/make_spacecraft.py; edit that script, not this file. -->\n"
        "<!-- Mass properties and their sources: urdf/README.md. -->\n"
        f'<robot name="{name}">\n'
        '  <material name="bus_gold"><color rgba="0.85 0.65 0.13 1"/></material>\n'
        '  <material name="arm_grey"><color rgba="0.6 0.6 0.65 1"/></material>\n'
    )
    return header + body_xml() + "".join(arm_xml(p, xyz) for p, xyz in arms) + "</robot>\n"


ROBOTS: dict[str, list[tuple[str, tuple[float, float, float]]]] = {
    "spacecraft_7dof": [("arm", SINGLE_MOUNT_XYZ)],
    "spacecraft_dual_7dof": [
        ("left", (BODY_SIZE[0] / 2, DUAL_MOUNT_Y, 0.0)),
        ("right", (BODY_SIZE[0] / 2, -DUAL_MOUNT_Y, 0.0)),
    ],
}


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
