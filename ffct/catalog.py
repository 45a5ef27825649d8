"""The robots shipped with ffct, addressable by name from the API and the CLI.

========================  =====  ===================================================
name                      nv     what it is
========================  =====  ===================================================
planar-two-arm            7      the paper's Table 1 laboratory robot (planar body)
spacecraft-7dof           13     400 kg spacecraft bus, one 7-DoF arm (urdf/)
spacecraft-dual-7dof      20     the same bus with two 7-DoF arms (urdf/)
panda-spacecraft          13     example-robot-data's Panda on a 400 kg bus
baxter-free-flyer         20     example-robot-data's Baxter, free-flyer root, head
                                 and grippers locked
========================  =====  ===================================================

The benchmarks' scaling family ``spacecraft-<k>x7dof`` (the same bus with ``k``
7-DoF arms, n = 6 + 7 k, :mod:`ffct.spacecraft`) also loads by name, without being
listed in :func:`names`.

Each entry also carries a "ready" configuration (named joint angles in degrees,
away from singularities) that the CLI, the analyses and the examples use.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from ffct.errors import RobotFileError, UnknownRobotError, suggestion
from ffct.robot import Robot, RobotRecipe, build_locked_model, load_robot


def urdf_dir() -> Path:
    """Directory of the URDFs shipped with ffct (``$FFCT_URDF_DIR`` overrides it).

    The top-level ``urdf/`` of the source tree is installed into the package as
    ``ffct/urdf`` when the package is built (``CMakeLists.txt``), for wheels and
    editable installs alike.
    """
    env = os.environ.get("FFCT_URDF_DIR")
    if env:
        return Path(env)
    # the package's directories (an editable install has the source tree's and the
    # installed one): importlib.resources would find the same, at 3 ms of imports
    import ffct

    for folder in ffct.__path__:
        if (Path(folder) / "urdf").is_dir():
            return Path(folder) / "urdf"
    return Path(ffct.__path__[0]) / "urdf"


@dataclass(frozen=True)
class CatalogEntry:
    """A named robot.

    Attributes:
        name: Catalog name.
        description: One line for humans.
        build: Builds the robot.
        ready_deg: Ready configuration, joint angles in degrees.
        reference: Where the model and its mass properties come from.
    """

    name: str
    description: str
    build: Callable[[], Robot] = field(repr=False)
    ready_deg: Mapping[str, float] = field(default_factory=dict)
    reference: str = ""


# The paper's configuration: 45 deg shoulders, 90 deg elbows, mirror symmetric, both
# endpoints in front of the body (see ffct/analysis for the sensitivity to this choice).
PLANAR_READY_DEG = {"left_shoulder": 45.0, "left_elbow": -90.0,
                    "right_shoulder": -45.0, "right_elbow": 90.0}

# 45 deg shoulder pitch, 90 deg elbow, wrist pitched back: tools straight ahead of the
# bus, Jacobian condition number 8.8 (urdf/README.md). Both arms share the same mount
# rotation, so the mirror image of a left pose negates the roll joints 1, 3, 5, 7.
_ARM7_READY_DEG = {"joint1": 0.0, "joint2": 45.0, "joint3": 0.0, "joint4": -90.0,
                   "joint5": 0.0, "joint6": 45.0, "joint7": 0.0}


def _arm7_ready(prefix: str, mirror: bool = False) -> dict[str, float]:
    sign = {"joint1": -1.0, "joint3": -1.0, "joint5": -1.0, "joint7": -1.0} if mirror else {}
    return {f"{prefix}_{k}": sign.get(k, 1.0) * v for k, v in _ARM7_READY_DEG.items()}


def _shipped(file: str, base: str, endpoints: Mapping[str, str], name: str) -> Robot:
    """A robot of a URDF that ffct ships, as :func:`ffct.load_robot` loads it (no SRDF).

    Without :func:`ffct.load_robot`'s own recipe (a hash of the file): :func:`load` gives
    the robot its catalog recipe.
    """
    from ffct.robot.loading import _load_robot

    return _load_robot(urdf_dir() / file, base, endpoints=endpoints, locked_joints=(),
                       keep_joints=(), srdf=False, gravity=False, name=name)[0]


def _planar_two_arm() -> Robot:
    return _shipped("planar_two_arm.urdf", "planar", {"left": "left_tip", "right": "right_tip"},
                    "planar-two-arm")


def _spacecraft_7dof() -> Robot:
    return _shipped("spacecraft_7dof.urdf", "free-flyer", {"arm": "arm_tool"}, "spacecraft-7dof")


def _spacecraft_dual_7dof() -> Robot:
    return _shipped("spacecraft_dual_7dof.urdf", "free-flyer",
                    {"left": "left_tool", "right": "right_tool"}, "spacecraft-dual-7dof")


def example_robot_urdf(robot: str) -> str:
    """Path of example-robot-data's URDF of ``robot`` ("panda", "talos", ...).

    The file is located without loading meshes or building a model.
    """
    from example_robot_data.robots_loader import ROBOTS, getModelPath  # lazy: slow import

    loader = ROBOTS[robot]
    relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    return os.path.join(getModelPath(relative), relative)


#: Spacecraft bus added under example-robot-data arms: 400 kg, 1.2 x 1.2 x 1.0 m box.
BUS_MASS = 400.0  # [kg]
BUS_SIZE = (1.2, 1.2, 1.0)  # [m]


def _panda_spacecraft() -> Robot:
    # finger_joint2 mimics finger_joint1: locking the leader locks both
    model, locked = build_locked_model(example_robot_urdf("panda"), "free-flyer",
                                       locked_joints=["panda_finger_joint1"])
    # The Panda's base link is mounted on the top face of the bus: bus centre 0.5 m below.
    bus = pin.Inertia.FromBox(BUS_MASS, *BUS_SIZE)
    model.inertias[1] = model.inertias[1] + pin.SE3(np.eye(3), np.array([0, 0, -0.5])).act(bus)
    return Robot(model, "free-flyer", name="panda-spacecraft",
                 endpoints={"arm": "panda_hand_tcp"}, locked=locked,
                 source="example-robot-data panda + 400 kg bus")


def _baxter_free_flyer() -> Robot:
    # each gripper's r_finger joint mimics its l_finger joint: locked with it
    model, locked = build_locked_model(example_robot_urdf("baxter"), "free-flyer",
                                       locked_joints=["head_pan", "l_gripper_l_finger_joint",
                                                      "r_gripper_l_finger_joint"])
    return Robot(model, "free-flyer", name="baxter-free-flyer",
                 endpoints={"left": "left_gripper", "right": "right_gripper"},
                 locked=locked,
                 source="example-robot-data baxter, free-flyer root, head and grippers locked")


_BAXTER_READY_ARM = {"s0": 0.0, "s1": -30.0, "e0": 0.0, "e1": 60.0, "w0": 0.0, "w1": 30.0,
                     "w2": 0.0}

CATALOG: Mapping[str, CatalogEntry] = MappingProxyType({
    e.name: e
    for e in [
        CatalogEntry("planar-two-arm",
                     "the paper's Table 1 robot: planar body with two two-link arms",
                     _planar_two_arm, PLANAR_READY_DEG, "paper, Table 1"),
        CatalogEntry("spacecraft-7dof", "400 kg spacecraft bus with one 7-DoF arm",
                     _spacecraft_7dof, _arm7_ready("arm"), "urdf/README.md"),
        CatalogEntry("spacecraft-dual-7dof", "400 kg spacecraft bus with two 7-DoF arms",
                     _spacecraft_dual_7dof,
                     {**_arm7_ready("left"), **_arm7_ready("right", mirror=True)},
                     "urdf/README.md"),
        CatalogEntry("panda-spacecraft",
                     "example-robot-data Panda (fingers locked) on a 400 kg bus",
                     _panda_spacecraft,
                     {"panda_joint2": -45.0, "panda_joint4": -135.0, "panda_joint6": 90.0,
                      "panda_joint7": 45.0}, "example-robot-data"),
        CatalogEntry("baxter-free-flyer",
                     "example-robot-data Baxter with a free-flyer root, head and grippers "
                     "locked", _baxter_free_flyer,
                     {**{f"left_{k}": v for k, v in _BAXTER_READY_ARM.items()},
                      **{f"right_{k}": v for k, v in _BAXTER_READY_ARM.items()}},
                     "example-robot-data"),
    ]
})


def names() -> tuple[str, ...]:
    """Names of the catalog robots."""
    return tuple(CATALOG)


def entry(name: str) -> CatalogEntry:
    """The catalog entry called ``name``.

    Raises:
        UnknownRobotError: No such entry (the message lists the valid names).
    """
    try:
        return CATALOG[name]
    except KeyError:
        raise UnknownRobotError(name, CATALOG) from None


def load(name_or_path: str | os.PathLike[str], base: str = "free-flyer",
         **kwargs: object) -> Robot:
    """Load a catalog robot by name, a URDF file by path, or an example-robot-data robot.

    Args:
        name_or_path: A catalog name (see :func:`names`), a path to a URDF file, or
            the name of an example-robot-data robot (:func:`example_robot_names`:
            "ur5", "panda", ...; loaded from its URDF with ``base``).
        base: Base kind for a URDF path (catalog robots know their own).
        **kwargs: Passed to :func:`ffct.load_robot` for a URDF path.

    Returns:
        The robot, with its :attr:`~ffct.robot.Robot.recipe` (kind "catalog" for a
        name, "urdf" for a path).

    Raises:
        UnknownRobotError: Neither a catalog name nor an existing file (the message
            suggests the closest names).
    """
    key = str(name_or_path)
    k = None if key in CATALOG else _family(key)
    if key in CATALOG or k is not None:
        if k is None:
            robot = CATALOG[key].build()
        else:
            from ffct import spacecraft

            robot = spacecraft.multi_arm_spacecraft(k)
        robot.recipe = RobotRecipe.of_catalog(key, robot)
        return robot
    path = Path(key).expanduser()
    if path.exists():
        return load_robot(path, base=base, **kwargs)  # type: ignore[arg-type]
    if key in example_robot_names():
        return load_robot(example_robot_urdf(key), base=base, **kwargs)  # type: ignore[arg-type]
    if key in _example_robot_loaders():
        raise RobotFileError(key, "example-robot-data describes this robot in SDF, not URDF; "
                             "ffct reads URDF: give the path of a URDF of it")
    nearby = _urdf_files_near(key)
    if key.endswith(".urdf"):
        hint = suggestion(key, nearby).strip()
        raise RobotFileError(key, "file not found" + (f"; {hint}" if hint else ""))
    raise UnknownRobotError(key, CATALOG, [*example_robot_names(), *nearby])


def _urdf_files_near(key: str) -> list[str]:
    """The ``.urdf`` files in the folder a path names, spelt as that path is."""
    folder = Path(key).expanduser().parent
    if not folder.is_dir():
        return []
    prefix = str(Path(key).parent)
    return sorted(p.name if prefix == "." else str(Path(prefix) / p.name)
                  for p in folder.glob("*.urdf"))


def _example_robot_loaders() -> tuple[str, ...]:
    from example_robot_data.robots_loader import ROBOTS  # lazy: slow import

    return tuple(ROBOTS)


def example_robot_names() -> tuple[str, ...]:
    """The robots example-robot-data describes in URDF, loadable by name (``"ur5"``)."""
    from example_robot_data.robots_loader import ROBOTS  # lazy: slow import

    return tuple(sorted(n for n, loader in ROBOTS.items()
                        if getattr(loader, "urdf_filename", "")))


def _family(name: str) -> int | None:
    """``k`` for a scaling-family name ``spacecraft-<k>x7dof``, else None.

    :mod:`ffct.spacecraft` (the family's generator) is imported only for such a name:
    no catalog name is one.
    """
    if not name.startswith("spacecraft-") or not name.endswith("x7dof"):
        return None
    from ffct import spacecraft

    return spacecraft.parse_family_name(name)


def has_ready_configuration(robot: Robot) -> bool:
    """Whether the catalog has a ready configuration for ``robot`` (by its name)."""
    return robot.name in CATALOG or _family(robot.name) is not None


def ready_configuration(robot: Robot, body: object = None) -> np.ndarray:
    """The catalog's ready configuration of ``robot`` (by its name), else neutral.

    Args:
        robot: A robot; its ``name`` selects the catalog entry.
        body: Optional body pose, as for :meth:`Robot.q_from_angles`.
    """
    angles = CATALOG[robot.name].ready_deg if robot.name in CATALOG else {}
    if robot.name not in CATALOG and _family(robot.name) is not None:
        from ffct import spacecraft

        angles = spacecraft.family_ready_deg(robot)
    known = {k: v for k, v in angles.items() if k in robot.joint_names}
    return robot.q_from_angles(known, degrees=True, body=body)  # type: ignore[arg-type]
