"""ffct's controllers in a Basilisk simulation: a ``SysModel`` that flies a robot in ``MJScene``.

Basilisk (AVS Lab's astrodynamics framework, ``pip install bsk``, the ``basilisk``
extra of ffct) simulates a MuJoCo multibody as a Basilisk dynamic object,
``Basilisk.simulation.mujoco.MJScene``, integrated by Basilisk's own integrators
beside its orbit, attitude and actuator models. :class:`FfctControl` is a Basilisk
module (a Python ``SysModel``): at its task's rate it reads the scene's state
message (``MJScene.stateOutMsg``: MuJoCo's ``qpos`` and ``qvel``), maps it to
Pinocchio's convention (:class:`ffct.simulation.mujoco_model.StateMap`, the one
mapping), runs an ffct :class:`~ffct.feedback.Tracker` (the PD law and a
full-order or simplified controller) and writes one ``SingleActuatorMsg`` per
joint, which the scene's joint motors hold until the next control step (a
zero-order hold)::

    from Basilisk.simulation import mujoco, svIntegrators
    from Basilisk.utilities import SimulationBaseClass, macros

    sim = SimulationBaseClass.SimBaseClass()
    sim.CreateNewProcess("dynamics").addTask(sim.CreateNewTask("control", macros.sec2nano(0.01)))
    mjcf = scene_mjcf(robot)                             # free body, a motor per joint
    scene = mujoco.MJScene(mjcf)
    scene.setIntegrator(svIntegrators.svIntegratorRKF45(scene))
    sim.AddModelToTask("control", scene)
    control = FfctControl(scene, tracker, mjcf)          # after the scene: it reads x(t_k)
    sim.AddModelToTask("control", control)
    sim.InitializeSimulation()
    control.set_state(q0, v0)                            # Pinocchio's (q, v)
    sim.ConfigureStopTime(macros.sec2nano(10.0))
    sim.ExecuteSimulation()
    log = control.log()                                  # t, q, v, torques, references

State conventions (bsk 2.12.1, whose ``MJScene`` integrates MuJoCo 3.11's own
vectors and writes them unchanged in ``stateOutMsg``): the free joint's ``qpos =
[p_world, quat (w, x, y, z)]``, ``qvel = [v_world, omega_body]``; Pinocchio's
free-flyer ``q = [p, quat (x, y, z, w)]``, ``v = [v_local, omega_local]`` at the
root joint frame. Basilisk's setters take the body's attitude as MRPs
``sigma_BN`` (:func:`mrp_from_quaternion`), its velocity in inertial axes and its
angular velocity in body axes. See docs/mujoco-basilisk.md.
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError, FfctError, MissingExtraError, MujocoModelError
from ffct.feedback import Tracker
from ffct.robot import Robot
from ffct.simulation.mujoco_model import (
    StateMap,
    compare_models,
    import_mujoco,
    model_source,
    robot_mjcf,
)

try:
    from Basilisk.architecture import messaging, sysModel
except ImportError:  # pragma: no cover - the extra is installed where the tests run
    raise MissingExtraError("ffct.integrations.basilisk", "bsk", "basilisk") from None

__all__ = ["SOURCES", "ControlLog", "FfctControl", "mrp_from_quaternion", "scene_mjcf"]

#: Where :func:`scene_mjcf` takes the robot from.
SOURCES = ("auto", "urdf", "pinocchio")

# MuJoCo's URDF import: keep every link as a body (a fixed root link would be fused
# into the world, its mass lost), no visual geometry, masses only from <inertial>
# (a link without one is massless, as in Pinocchio), principal inertias as given.
_COMPILER = {"fusestatic": "false", "discardvisual": "true", "inertiafromgeom": "false",
             "balanceinertia": "false", "angle": "radian"}


def scene_mjcf(robot: Robot, *, source: str = "auto", seed: int = 0) -> str:
    """MJCF text of a free-flying robot for Basilisk's ``MJScene``, with a motor per joint.

    From the robot's URDF through MuJoCo's own URDF import (``source="urdf"``):
    ``fusestatic="false"`` (the default would fuse a fixed root link into the
    world and drop its mass) and ``inertiafromgeom="false"``, without visual or
    collision geometry; then a free joint on the root link, named after
    Pinocchio's root joint. Or from the robot's Pinocchio model
    (``source="pinocchio"``, :func:`ffct.simulation.mujoco_model.robot_mjcf`): for
    a robot built in Python, carrying payloads or with locked joints. ``"auto"``
    tries the URDF first and takes the Pinocchio model when the URDF does not give
    the robot's model (a locked gripper, a payload).

    Either way: one motor per hinge or slide joint, named after the joint (gear 1,
    no control range: its input is the joint torque [N m] or force [N]), a site per
    endpoint frame (named after the frame), zero gravity, contacts disabled,
    numbers at full precision (MuJoCo's XML writer keeps six digits). The joint
    limits and effort limits of the URDF stay as MuJoCo imports them (``range``,
    and ``actuatorfrcrange``, which clamps the motor). The compiled model is
    checked against the robot's Pinocchio model
    (:func:`ffct.simulation.mujoco_model.compare_models`: masses, mass matrix and
    joint placements to 1e-9); an XML comment at the top says which source was
    used and what the check measured.

    Args:
        robot: A free-flyer robot.
        source: One of :data:`SOURCES`.
        seed: Seed of the random state at which the models are compared.

    Returns:
        The MJCF text, for ``Basilisk.simulation.mujoco.MJScene(text)`` and
        :class:`FfctControl`.

    Raises:
        MissingExtraError: The ``mujoco`` package is not installed.
        ConfigurationError: Not a free-flyer, an unknown ``source``, or ``"urdf"``
            for a robot without a URDF file.
        MujocoModelError: MuJoCo cannot compile the robot, or the compiled model is
            not the robot's.
    """
    mujoco = import_mujoco("scene_mjcf")
    if robot.base != "free-flyer":
        raise ConfigurationError("robot", f"'{robot.name}' has base {robot.base!r}; a Basilisk "
                                 "scene floats its body: load it with base='free-flyer'")
    if source not in SOURCES:
        raise ConfigurationError("source", f"unknown {source!r}; choose one of: "
                                 f"{', '.join(SOURCES)}")
    kind, path = model_source(robot)
    if source == "urdf" and kind != "urdf":
        raise ConfigurationError("source", f"robot '{robot.name}' has no URDF to import "
                                 f"({robot.source or 'built in Python'}"
                                 f"{', with payloads' if robot.payloads else ''}); use "
                                 "source='pinocchio'")
    tries = [k for k in ("urdf", "pinocchio") if source in ("auto", k)
             and (k == "pinocchio" or kind == "urdf")]
    reasons = []
    for k in tries:
        origin = f"MuJoCo's import of {path}" if k == "urdf" else "ffct's Pinocchio model"
        try:
            spec = _urdf_spec(mujoco, robot, path) if k == "urdf" else \
                mujoco.MjSpec.from_string(robot_mjcf(robot))
            _finish(mujoco, spec, robot)
            model = spec.compile()
            text = _full_precision(spec.to_xml(), model, mujoco)
            compiled = mujoco.MjModel.from_xml_string(text)
            comparison = compare_models(robot, compiled, _state_map(mujoco, robot, compiled),
                                        seed)
        except (ValueError, MujocoModelError) as exc:
            reasons.append(f"{origin}: {getattr(exc, 'reason', exc)}")
            continue
        if comparison.agrees():
            return (f"<!-- ffct.integrations.basilisk.scene_mjcf of '{robot.name}': "
                    f"{origin}; {comparison.describe()} -->\n{text}")
        reasons.append(f"{origin}: {comparison.describe()}")
    raise MujocoModelError(robot.name, "; ".join(reasons))


def _urdf_spec(mujoco: ModuleType, robot: Robot, path: Any) -> Any:
    """MuJoCo's import of the URDF as ffct read it, with a free joint on the root link."""
    from ffct.robot.urdf import describe_urdf

    with warnings.catch_warnings():  # the repairs were announced when the robot loaded
        warnings.simplefilter("ignore")
        description = describe_urdf(path, robot.base)
    root = ET.fromstring(description.xml)
    for link in root.iter("link"):
        for element in [e for e in link if e.tag in ("visual", "collision")]:
            link.remove(element)
    ET.SubElement(ET.SubElement(root, "mujoco"), "compiler", _COMPILER)
    spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    spec.worldbody.first_body().add_freejoint(name=robot.model.names[robot.body_joint_id])
    model = robot.model
    for frame in sorted(set(robot.endpoints.values())):
        f = model.frames[model.getFrameId(frame)]
        spec.body(_child_body(model, f.parentJoint)).add_site(
            name=frame, pos=f.placement.translation.tolist(),
            quat=pin.Quaternion(f.placement.rotation).coeffs()[[3, 0, 1, 2]].tolist())
    return spec


def _finish(mujoco: ModuleType, spec: Any, robot: Robot) -> None:
    """Zero gravity (unless the robot has it), no contacts, a motor on every joint."""
    spec.option.gravity = robot.model.gravity.linear.tolist()
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    for joint in spec.joints:
        if joint.type in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            spec.add_actuator(name=joint.name, target=joint.name,
                              trntype=mujoco.mjtTrn.mjTRN_JOINT)


def _numbers(values: np.ndarray) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(values))


def _full_precision(text: str, model: Any, mujoco: Any) -> str:
    """``text`` with every body's and site's placement, inertia and joint axis from ``model``."""
    tree = ET.fromstring(text)
    compiler = tree.find("compiler")
    if compiler is None:
        compiler = ET.Element("compiler")
        tree.insert(0, compiler)
    compiler.set("inertiafromgeom", "false")  # a massless link stays massless on reload
    compiler.set("balanceinertia", "false")
    for body in tree.iter("body"):
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body.get("name"))
        body.set("pos", _numbers(model.body_pos[i]))
        body.set("quat", _numbers(model.body_quat[i]))
        inertial = body.find("inertial")
        if inertial is not None:
            inertial.attrib.pop("fullinertia", None)
            inertial.set("pos", _numbers(model.body_ipos[i]))
            inertial.set("quat", _numbers(model.body_iquat[i]))
            inertial.set("mass", repr(float(model.body_mass[i])))
            inertial.set("diaginertia", _numbers(model.body_inertia[i]))
        for joint in body.findall("joint"):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint.get("name"))
            if int(model.jnt_type[j]) != mujoco.mjtJoint.mjJNT_FREE:
                joint.set("pos", _numbers(model.jnt_pos[j]))
                joint.set("axis", _numbers(model.jnt_axis[j]))
                if "range" in joint.attrib:
                    joint.set("range", _numbers(model.jnt_range[j]))
        for site in body.findall("site"):
            k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site.get("name"))
            site.set("pos", _numbers(model.site_pos[k]))
            site.set("quat", _numbers(model.site_quat[k]))
    return ET.tostring(tree, encoding="unicode")


def _state_map(mujoco: ModuleType, robot: Robot, model: Any) -> StateMap:
    """The state map of a compiled scene: its free joint stands for the robot's body."""
    free = [j for j in range(model.njnt) if int(model.jnt_type[j]) == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1:
        raise MujocoModelError(robot.name, f"the scene needs one free joint (the body), has "
                               f"{len(free)}")
    return StateMap(robot, model, int(model.jnt_dofadr[free[0]]))


def mrp_from_quaternion(quaternion_xyzw: np.ndarray) -> np.ndarray:
    """Basilisk's attitude (modified Rodrigues parameters ``sigma_BN``) of a quaternion.

    Args:
        quaternion_xyzw: Pinocchio's quaternion (x, y, z, w), world from body.

    Returns:
        ``sigma = (x, y, z) / (1 + w)`` with ``w >= 0`` (the short rotation, ``|sigma|
        <= 1``), which Basilisk's ``MJBody.setAttitude`` turns back into MuJoCo's
        quaternion (w, x, y, z).
    """
    x, y, z, w = np.asarray(quaternion_xyzw, dtype=float) / np.linalg.norm(quaternion_xyzw)
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    return np.array([x, y, z]) / (1.0 + w)


@dataclass(frozen=True)
class ControlLog:
    """What :class:`FfctControl` saw and did at each control step.

    Attributes:
        t: Simulation time [s], (n,).
        q: Measured configuration, Pinocchio's convention, (n, nq).
        v: Measured velocity, Pinocchio's convention, (n, nv).
        tau: Commanded joint torques [N m or N], (n, n_joints), in v order.
        reference: Reference position of each task frame [m], world axes,
            (n, n_tasks, 3).
        position: Measured position of each task frame [m] (Pinocchio's kinematics
            at the measured state), world axes, (n, n_tasks, 3).
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    reference: np.ndarray
    position: np.ndarray

    @property
    def error(self) -> np.ndarray:
        """Position error norm ``|position - reference|`` of each task [m], (n, n_tasks)."""
        return np.linalg.norm(self.position - self.reference, axis=-1)


class FfctControl(sysModel.SysModel):
    """A Basilisk module that runs an ffct :class:`~ffct.feedback.Tracker` on an ``MJScene``.

    Add it to a task after the scene (the same task, added later, or a lower
    priority): at each of its steps the scene has integrated up to ``t_k`` and
    written ``stateOutMsg``; the module reads it, maps MuJoCo's ``(qpos, qvel)`` to
    Pinocchio's ``(q, v)`` (:class:`ffct.simulation.mujoco_model.StateMap`),
    computes the torques for ``[t_k, t_k+1)`` and writes them to the joint motors'
    ``actuatorInMsg``; the scene reads them at every integrator stage, so they are
    held over the step. The references are evaluated at the simulation time [s].

    Args:
        scene: The ``Basilisk.simulation.mujoco.MJScene`` built from ``mjcf``, not
            yet initialized.
        tracker: The control law: PD, references and an ffct controller whose robot
            is the scene's (a free-flyer).
        mjcf: The MJCF text the scene was built from (:func:`scene_mjcf`): MuJoCo
            compiles it here to find where each joint's state is and what each
            actuator does (Basilisk does not say).
        actuators: ``{joint name: actuator name}``; default: each joint's actuator
            is named after it (as :func:`scene_mjcf` names them). Each must be a
            motor of gear 1 on its joint: its input is the joint's torque.
        model_tag: Basilisk's ``ModelTag`` of the module.

    Raises:
        ConfigurationError: MJCF that MuJoCo cannot compile, an actuator that is
            missing or not a unit motor on its joint, or a scene without the MJCF's
            bodies, joints or actuators.
        MujocoModelError: The MJCF's joints are not the robot's (one free joint and
            a hinge or slide per joint, by name).
    """

    def __init__(self, scene: Any, tracker: Tracker, mjcf: str, *,
                 actuators: Mapping[str, str] | None = None,
                 model_tag: str = "ffctControl") -> None:
        super().__init__()
        mujoco = import_mujoco("FfctControl")
        self.ModelTag = model_tag
        self.tracker = tracker
        robot = tracker.controller.robot
        try:
            model = mujoco.MjModel.from_xml_string(mjcf)
        except ValueError as exc:
            raise ConfigurationError("mjcf", f"MuJoCo cannot compile it: {exc}") from None
        #: The map between MuJoCo's state vectors and Pinocchio's.
        self.state = _state_map(mujoco, robot, model)

        def name(kind: Any, i: int) -> str:
            return mujoco.mj_id2name(model, kind, i)

        body_of = {name(mujoco.mjtObj.mjOBJ_JOINT, j):
                   name(mujoco.mjtObj.mjOBJ_BODY, int(model.jnt_bodyid[j]))
                   for j in range(model.njnt)}
        root = name(mujoco.mjtObj.mjOBJ_BODY, int(model.jnt_bodyid[model.dof_jntid[
            self.state.root_dof]]))
        self._root = _scene_call(scene.getBody, root, "body")
        self._joints = [j.name for j in self.state.joints]  # Pinocchio's v order
        self._scalar = {j: _scene_call(_scene_call(scene.getBody, body_of[j], "body")
                                       .getScalarJoint, j, "scalar joint") for j in self._joints}
        actuators = dict(actuators or {})
        self.stateInMsg = messaging.MJSceneStateMsgReader()
        self.stateInMsg.subscribeTo(scene.stateOutMsg)
        self.torqueOutMsgs = {}
        for joint in self._joints:
            actuator = actuators.get(joint, joint)
            _check_motor(mujoco, model, actuator, joint)
            self.torqueOutMsgs[joint] = messaging.SingleActuatorMsg()
            _scene_call(scene.getSingleActuator, actuator, "single actuator") \
                .actuatorInMsg.subscribeTo(self.torqueOutMsgs[joint])
        self._checked = False
        self._set: tuple[np.ndarray, np.ndarray] | None = None  # MuJoCo's state set_state put
        self._rows: list[tuple] = []
        #: The ffct error that stopped the last run (``None`` while all went well).
        self.failure: FfctError | None = None

    def _check_scene(self) -> None:
        """Basilisk's addresses must be the MJCF's (they exist once the scene is initialized)."""
        if self._checked:
            return
        if not self.stateInMsg.isWritten():
            raise ConfigurationError("FfctControl", "the scene's stateOutMsg was never written: "
                                     "add the MJScene to a task before this module")
        s = self.state
        payload = self.stateInMsg()
        free = self._root.getFreeJoint()
        theirs = [(len(payload.qpos), len(payload.qvel)), (free.getQposAdr(), free.getQvelAdr())]
        ours = [(s.mj_nq, s.mj_nv), (s.root_qpos, s.root_dof)]
        for j in s.joints:
            joint = self._scalar[j.name]
            theirs.append((joint.getQposAdr(), joint.getQvelAdr()))
            ours.append((j.qpos, j.dof))
        if theirs != ours:
            raise ConfigurationError("mjcf", "the scene was not built from it: (nq, nv), the "
                                     f"free joint's and each joint's addresses are {theirs} in "
                                     f"the scene, {ours} in the MJCF")
        self._checked = True

    def _is_set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> bool:
        """Whether ``(qpos, qvel)`` is what :meth:`set_state` put (a quaternion up to sign)."""
        assert self._set is not None
        quat = slice(self.state.root_qpos + 3, self.state.root_qpos + 7)
        rest = np.ones(qpos.size, dtype=bool)
        rest[quat] = False
        return bool(np.allclose(qpos[rest], self._set[0][rest], rtol=0.0, atol=1e-12)
                    and abs(abs(qpos[quat] @ self._set[0][quat]) - 1.0) < 1e-12
                    and np.allclose(qvel, self._set[1], rtol=0.0, atol=1e-12))

    def Reset(self, CurrentSimNanos: int) -> None:  # noqa: N802, N803 - Basilisk's names
        """Zero torques and an empty log; the scene's addresses checked if it is ready."""
        self._rows = []
        self.failure = None
        for msg in self.torqueOutMsgs.values():
            msg.write(messaging.SingleActuatorMsgPayload(input=0.0), CurrentSimNanos,
                      self.moduleID)
        if self.stateInMsg.isWritten():
            try:
                self._check_scene()
            except FfctError as exc:
                self.failure = exc
                raise

    def UpdateState(self, CurrentSimNanos: int) -> None:  # noqa: N802, N803
        """One control step: state message -> Pinocchio's (q, v) -> tracker -> joint torques.

        Basilisk turns an exception raised here (or in :meth:`Reset`) into
        ``RuntimeError("SWIG director method error...")``; the ffct error that
        stopped the run is kept in :attr:`failure`.
        """
        try:
            self._step(CurrentSimNanos)
        except FfctError as exc:
            self.failure = exc
            raise

    def _step(self, CurrentSimNanos: int) -> None:  # noqa: N803
        self._check_scene()
        payload = self.stateInMsg()
        qpos = np.asarray(payload.qpos, dtype=float).reshape(-1)
        qvel = np.asarray(payload.qvel, dtype=float).reshape(-1)
        stale = self.stateInMsg.timeWritten() != CurrentSimNanos
        if self._set is not None:  # the first step after set_state must see that state
            stale = stale or not self._is_set_state(qpos, qvel)
            self._set = None
        if stale:
            raise ConfigurationError("FfctControl", "the scene's state message is older than "
                                     f"t = {CurrentSimNanos * 1e-9:.9g} s: add this module "
                                     "after the MJScene (the same task, added later) so that "
                                     "it reads the state the scene integrated to")
        q, v = self.state.to_pinocchio(qpos, qvel)
        t = CurrentSimNanos * 1e-9
        desired, samples = self.tracker.desired(t, q, v)
        result = self.tracker.controller.compute(q, v, desired)
        for joint, tau in zip(self._joints, result.tau, strict=True):
            msg = messaging.SingleActuatorMsgPayload(input=float(tau))
            self.torqueOutMsgs[joint].write(msg, CurrentSimNanos, self.moduleID)
        states = self.tracker.controller.task_state(q, v)
        self._rows.append((t, q, v, np.array(result.tau), [s.position for s in samples],
                           [s.position for s in states]))

    def set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        """Put the scene in Pinocchio's state ``(q, v)``; call it after ``InitializeSimulation``.

        Through Basilisk's setters: the root body's position, attitude (MRPs,
        :func:`mrp_from_quaternion`), velocity (world axes) and angular velocity
        (body axes), then each joint's angle and rate.

        Raises:
            ConfigurationError: ``q`` or ``v`` of the wrong size or not finite.
        """
        robot = self.tracker.controller.robot
        q = robot.check_q(q, "q")
        v = robot.check_v(v, "v")
        body_q, body_v = q[robot.body_q], v[robot.body_v]
        rotation = pin.Quaternion(body_q[3:7]).normalized().toRotationMatrix()
        self._root.setPosition(body_q[:3].tolist())
        self._root.setAttitude(mrp_from_quaternion(body_q[3:7]).tolist())
        self._root.setVelocity((rotation @ body_v[:3]).tolist())
        self._root.setAttitudeRate(body_v[3:6].tolist())
        for j in self.state.joints:
            angle = math.atan2(q[j.q + 1], q[j.q]) if j.unbounded else float(q[j.q])
            self._scalar[j.name].setPosition(angle)
            self._scalar[j.name].setVelocity(float(v[j.v]))
        self._set = self.state.to_mujoco(q, v)

    def log(self) -> ControlLog:
        """The control steps so far (since the last ``Reset``).

        Raises:
            ConfigurationError: No step has run yet.
        """
        if not self._rows:
            raise ConfigurationError("FfctControl.log", "no control step has run yet")
        t, q, v, tau, ref, pos = zip(*self._rows, strict=True)
        return ControlLog(np.array(t), np.array(q), np.array(v), np.array(tau), np.array(ref),
                          np.array(pos))


def _child_body(model: pin.Model, joint: int) -> str:
    """The link a joint moves: the first BODY frame attached to the joint's own frame."""
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint == joint:
            return frame.name
    return model.names[joint]


def _check_motor(mujoco: ModuleType, model: Any, actuator: str, joint: str) -> None:
    """The actuator exists and applies its input as the joint's torque (gear 1, no dynamics)."""
    a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator)
    if a < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(model.nu)]
        raise ConfigurationError(f"actuator {actuator!r}", f"not in the MJCF (joint {joint!r}); "
                                 f"actuators are: {', '.join(n or '?' for n in names) or 'none'}"
                                 " (pass actuators={joint: name})")
    target = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    motor = (int(model.actuator_trntype[a]) == mujoco.mjtTrn.mjTRN_JOINT
             and int(model.actuator_trnid[a, 0]) == target
             and int(model.actuator_dyntype[a]) == mujoco.mjtDyn.mjDYN_NONE
             and int(model.actuator_gaintype[a]) == mujoco.mjtGain.mjGAIN_FIXED
             and int(model.actuator_biastype[a]) == mujoco.mjtBias.mjBIAS_NONE
             and model.actuator_gainprm[a, 0] == 1.0 and model.actuator_gear[a, 0] == 1.0
             and not model.actuator_ctrllimited[a])
    if not motor:
        raise ConfigurationError(f"actuator {actuator!r}", f"must be a motor on joint {joint!r} "
                                 "with gear 1 and no control range (its input is the torque)")


def _scene_call(getter: Any, name: str, kind: str) -> Any:
    """``getter(name)``, Basilisk's error turned into ffct's (one line)."""
    try:
        return getter(name)
    except Exception as exc:  # Basilisk raises its own BasiliskError (an Exception)
        if type(exc).__name__ != "BasiliskError":
            raise
        raise ConfigurationError(f"MJScene {kind} {name!r}", f"not found ({exc}): was the scene "
                                 "built from this MJCF?") from None
