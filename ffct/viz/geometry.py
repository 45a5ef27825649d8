"""What the pictures draw: a Pinocchio visual ``GeometryModel`` on a robot's own model.

:func:`robot_geometry` finds the robot's URDF (a file path, an example-robot-data
robot, or the in-memory spacecraft family), reads its ``<visual>`` elements with
Pinocchio (``package://`` paths resolved through ``example_robot_data``), and moves
each geometry onto ``robot.model`` by frame name, so reduced models (locked
joints), payloads and the cooperative assembly (robot + object) all get their
pictures. Where that fails (a mesh file is missing, a model without a URDF) the
robot is drawn as a stick figure built from its kinematics and mass properties,
with a :class:`VizWarning`, never an error.

Shapes that stand for mass properties use the *equivalent box*: the uniform solid
box with the same mass and principal inertias (edges ``a_i^2 = 6 (I_j + I_k - I_i)
/ m``), centred at the centre of mass along the principal axes. The grasped object
of a cooperative run is drawn that way, and so is the body of a stick figure.
"""

from __future__ import annotations

import os
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.robot import Robot

__all__ = ["ObjectShape", "RobotGeometry", "VizWarning", "equivalent_box", "robot_geometry"]

#: RGBA colours shared by every picture: body, arms, grasped object.
BODY_RGBA = (0.62, 0.16, 0.12, 1.0)
ARM_RGBA = (0.16, 0.36, 0.78, 1.0)
OBJECT_RGBA = (0.20, 0.62, 0.22, 1.0)

#: Catalog robots built from example-robot-data URDFs: catalog name -> ERD name.
_ERD_ROBOTS = {"panda-spacecraft": "panda", "baxter-free-flyer": "baxter"}
#: Catalog robots whose body mass was added to a URDF link (a bus under an arm): their
#: body is drawn as the equivalent box of the body's mass properties.
_ADDED_BODY = ("panda-spacecraft",)

_STICK_RADIUS = 0.012  # [m], relative to a 1 m robot; scaled with the robot's size


class VizWarning(UserWarning):
    """A picture drawn with less than the robot's full geometry (e.g. a stick figure)."""


@dataclass(frozen=True)
class ObjectShape:
    """A grasped object to draw as its equivalent box.

    Attributes:
        frame: Frame of the object in the robot model (origin and axes of the object).
        mass: [kg].
        com: Centre of mass in the object frame [m], (3,).
        inertia: Rotational inertia about the centre of mass, object axes [kg m^2].
    """

    frame: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class RobotGeometry:
    """A robot and the visual geometry attached to its model.

    Attributes:
        robot: The robot whose ``model`` the geometry refers to.
        visual: Visual geometry objects, parent joints and frames of ``robot.model``.
        stick: True if the robot is drawn as a stick figure (no usable URDF visuals).
        object_names: Names of the geometry objects that draw a grasped object.
        source: Where the geometry came from (URDF path or "stick figure").
    """

    robot: Robot
    visual: pin.GeometryModel
    stick: bool
    object_names: tuple[str, ...] = ()
    source: str = ""


def equivalent_box(mass: float, inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges [m] and axes (columns) of the uniform box with this mass and inertia.

    Args:
        mass: [kg], positive.
        inertia: Rotational inertia about the centre of mass [kg m^2], (3, 3).

    Returns:
        ``(edges, axes)``: (3,) edge lengths (0 for a point mass) and the (3, 3)
        rotation whose columns are the principal axes.
    """
    moments, axes = np.linalg.eigh(np.asarray(inertia, dtype=float))
    total = moments.sum()
    edges = np.sqrt(np.clip(6.0 * (total - 2.0 * moments) / max(mass, 1e-12), 0.0, None))
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1.0
    return edges, axes


def _color(g: pin.GeometryObject, rgba: tuple[float, ...]) -> pin.GeometryObject:
    g.meshColor = np.array(rgba)
    g.overrideMaterial = False
    return g


def _geometry_object(name: str, joint: int, frame: int, placement: pin.SE3, shape: object,
                     rgba: tuple[float, ...]) -> pin.GeometryObject:
    g = pin.GeometryObject(name, joint, frame, placement, shape)
    return _color(g, rgba)


def _cylinder_between(a: np.ndarray, b: np.ndarray) -> pin.SE3 | None:
    """Placement of a z-axis cylinder whose axis runs from ``a`` to ``b``."""
    d = b - a
    length = float(np.linalg.norm(d))
    if length < 1e-6:
        return None
    z = d / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return pin.SE3(np.column_stack([x, np.cross(z, x), z]), (a + b) / 2)


def _robot_size(robot: Robot) -> float:
    """A length scale: the largest distance from the body origin to a joint or endpoint [m]."""
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    origin = data.oMi[robot.body_joint_id].translation
    pts = [data.oMi[j].translation for j in range(1, model.njoints)]
    pts += [data.oMf[a.endpoint_id].translation for a in robot.arms]
    return max(0.3, max(float(np.linalg.norm(p - origin)) for p in pts))


def stick_figure(robot: Robot) -> pin.GeometryModel:
    """A stick figure of ``robot``.

    Cylinders between consecutive joint origins and to each endpoint, spheres at the
    joints, and the body's equivalent box (see the module docstring).
    """
    import coal

    model = robot.model
    geom = pin.GeometryModel()
    scale = _robot_size(robot)
    radius = _STICK_RADIUS * scale
    body = robot.body_joint_id
    for j in range(1, model.njoints):
        parent = model.parents[j]
        frame = model.getFrameId(model.names[j])
        if j != body:
            geom.addGeometryObject(_geometry_object(
                f"stick_joint_{model.names[j]}", j, frame, pin.SE3.Identity(),
                coal.Sphere(1.6 * radius), ARM_RGBA))
        if parent not in (0, body):  # a link of an arm: parent joint to this joint
            offset = model.jointPlacements[j].translation
            seg = _cylinder_between(np.zeros(3), offset)
            if seg is not None:
                geom.addGeometryObject(_geometry_object(
                    f"stick_{model.names[parent]}_{model.names[j]}", parent,
                    model.getFrameId(model.names[parent]), seg,
                    coal.Cylinder(radius, float(np.linalg.norm(offset))), ARM_RGBA))
    for arm in robot.arms:
        f = model.frames[arm.endpoint_id]
        last = f.parentJoint
        seg = _cylinder_between(np.zeros(3), f.placement.translation)
        if seg is not None and last != body:
            geom.addGeometryObject(_geometry_object(
                f"stick_{model.names[last]}_{f.name}", last, arm.endpoint_id, seg,
                coal.Cylinder(radius, float(np.linalg.norm(f.placement.translation))),
                ARM_RGBA))
        geom.addGeometryObject(_geometry_object(
            f"stick_tip_{f.name}", last, arm.endpoint_id, f.placement,
            coal.Sphere(2.0 * radius), ARM_RGBA))
    if body > 0:  # a planar body stays thin, under the arms' plane
        geom.addGeometryObject(_body_box(robot, 4.0 * radius,
                                         0.2 * scale if robot.base == "planar" else None))
    return geom


def _body_box(robot: Robot, minimum: float, height: float | None = None) -> pin.GeometryObject:
    """The body's equivalent box.

    Its edges are at least ``minimum`` [m]; the one along the principal axis nearest
    z at most ``height`` [m].
    """
    import coal

    model, body = robot.model, robot.body_joint_id
    inertia = model.inertias[body]
    edges, axes = equivalent_box(inertia.mass, inertia.inertia)
    edges = np.maximum(edges, minimum)
    if height is not None:
        k = int(np.argmax(np.abs(axes[2])))
        edges[k] = min(edges[k], height)
    return _geometry_object("body_box", body, model.getFrameId(model.names[body]),
                            pin.SE3(axes, inertia.lever), coal.Box(*edges), BODY_RGBA)


def package_dirs() -> list[str]:
    try:
        import example_robot_data  # noqa: F401  (the models ship with the package)
        from example_robot_data.robots_loader import getModelPath
    except ImportError:
        return []
    robots = Path(getModelPath("panda_description/urdf/panda.urdf"))
    return [str(robots.parent.parent), str(robots.parent), str(robots)]


def _erd_urdf(name: str) -> str:
    from example_robot_data.robots_loader import ROBOTS, getModelPath

    loader = ROBOTS[name]
    relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    return os.path.join(getModelPath(relative), relative)


def _base_name(robot: Robot) -> str:
    """The catalog name of a robot or of the robot inside a cooperative assembly."""
    return robot.name.split("+", 1)[0]


def _urdf_source(robot: Robot) -> tuple[str, bool] | None:
    """``(path or XML text, is_text)`` of the robot's URDF, or None if it has none."""
    from ffct import catalog, spacecraft

    name = _base_name(robot)
    k = spacecraft.parse_family_name(name)
    if k is not None:
        return spacecraft.robot_xml(spacecraft.family_name(k),
                                    spacecraft.multi_arm_mounts(k)), True
    if name in _ERD_ROBOTS:
        try:
            return _erd_urdf(_ERD_ROBOTS[name]), False
        except (ImportError, KeyError, OSError):
            return None
    if name in catalog.CATALOG and name not in _ERD_ROBOTS:
        src = Path(catalog.load(name).source)
        return (str(src), False) if src.is_file() else None
    src = Path(robot.source)
    return (str(src), False) if robot.source and src.is_file() else None


def _root_joint(robot: Robot) -> pin.JointModel | None:
    if robot.base == "planar":
        return pin.JointModelPlanar()
    if robot.base == "free-flyer":
        return pin.JointModelFreeFlyer()
    return None


def _read_visuals(robot: Robot, source: str, is_text: bool) -> pin.GeometryModel:
    """The URDF's visual geometry on a model built from the same URDF."""
    root = _root_joint(robot)
    dirs = package_dirs()
    if not is_text:
        dirs.insert(0, str(Path(source).parent))
    if is_text:
        full = pin.buildModelFromXML(source, root) if root else pin.buildModelFromXML(source)
        geom = pin.buildGeomFromUrdfString(full, source, pin.GeometryType.VISUAL,
                                           package_dirs=dirs)
    else:
        full = pin.buildModelFromUrdf(source, root) if root else pin.buildModelFromUrdf(source)
        geom = pin.buildGeomFromUrdf(full, source, pin.GeometryType.VISUAL, package_dirs=dirs)
    return _moved_onto(geom, full, robot.model)


def _moved_onto(geom: pin.GeometryModel, full: pin.Model, target: pin.Model) -> pin.GeometryModel:
    """Reattach each geometry to the frame of the same name in ``target``."""
    out = pin.GeometryModel()
    for g in geom.geometryObjects:
        name = full.frames[g.parentFrame].name
        if not target.existFrame(name):
            continue  # a link the reduced model lost (e.g. merged away); nothing to draw
        fid = target.getFrameId(name)
        frame_full, frame_target = full.frames[g.parentFrame], target.frames[fid]
        moved = pin.GeometryObject(g)
        moved.parentJoint = frame_target.parentJoint
        moved.parentFrame = fid
        moved.placement = frame_target.placement * frame_full.placement.inverse() * g.placement
        out.addGeometryObject(moved)
    return out


def _first_line(exc: Exception) -> str:
    """The informative line of a Pinocchio/coal error (coal's start with its source file)."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()] or [repr(exc)]
    return next((line.split("message:", 1)[1].strip() for line in lines
                 if line.startswith("message:")), lines[0])


def _object_box(robot: Robot, obj: ObjectShape) -> pin.GeometryObject:
    import coal

    model = robot.model
    fid = model.getFrameId(obj.frame)
    frame = model.frames[fid]
    edges, axes = equivalent_box(obj.mass, obj.inertia)
    edges = np.maximum(edges, 0.02)
    local = pin.SE3(axes, np.asarray(obj.com, dtype=float))
    return _geometry_object(f"object_{obj.frame}", frame.parentJoint, fid,
                            frame.placement * local, coal.Box(*edges), OBJECT_RGBA)


def robot_geometry(robot: Robot, obj: ObjectShape | None = None,
                   stick: bool = False) -> RobotGeometry:
    """The visual geometry of ``robot`` on ``robot.model``, and of a grasped object.

    Args:
        robot: Any robot: a catalog robot, a URDF robot, a reduced model, or a
            cooperative assembly (robot + object).
        obj: The grasped object, drawn as its equivalent box at its frame.
        stick: Draw a stick figure even if URDF visuals exist.

    Returns:
        The geometry; ``stick`` is True when the URDF had no usable visuals. A
        missing mesh, an unreadable URDF, or a URDF without ``<visual>`` elements
        gives a stick figure and a :class:`VizWarning` naming the cause.
    """
    geom, source, used_stick = None, "stick figure", True
    if not stick:
        found = _urdf_source(robot)
        reason = f"'{robot.name}' has no URDF file ({robot.source or 'built in memory'})"
        if found is not None:
            text, is_text = found
            label = "generated URDF" if is_text else text
            try:
                geom = _read_visuals(robot, text, is_text)
                if geom.ngeoms == 0:
                    reason, geom = f"{label} has no <visual> elements", None
                else:
                    source, used_stick = label, False
                    if _base_name(robot) in _ADDED_BODY:
                        geom.addGeometryObject(_body_box(robot, 0.05))
            except (ValueError, RuntimeError, OSError, ET.ParseError) as exc:
                reason, geom = f"cannot read the visuals of {label} ({_first_line(exc)})", None
        if geom is None:
            warnings.warn(f"drawing '{robot.name}' as a stick figure: {reason}", VizWarning,
                          stacklevel=2)
    if geom is None:
        geom = stick_figure(robot)
    names: tuple[str, ...] = ()
    if obj is not None:
        box = _object_box(robot, obj)
        geom.addGeometryObject(box)
        names = (box.name,)
    return RobotGeometry(robot, geom, used_stick, names, source)


def bounding_radius(geometry: RobotGeometry, q: np.ndarray) -> float:
    """Distance from the body origin to the farthest geometry origin at ``q`` [m]."""
    model = geometry.robot.model
    data = model.createData()
    gdata = pin.GeometryData(geometry.visual)
    pin.updateGeometryPlacements(model, data, geometry.visual, gdata, q)
    origin = data.oMi[geometry.robot.body_joint_id].translation
    far = [float(np.linalg.norm(m.translation - origin)) for m in gdata.oMg]
    return max([0.3, *far])
