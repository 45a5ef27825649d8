"""How two hands hold an object: the grasping frames, where they hold it, and how."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ffct.errors import GraspError
from ffct.robot import Robot

#: Grasp kinds: a rigid grasp transmits a full wrench, a point grasp only a force.
GRASP_KINDS = ("rigid", "point")


def _se3(placement: object, what: str) -> pin.SE3:
    if isinstance(placement, pin.SE3):
        return placement.copy()
    arr = np.asarray(placement, dtype=float)
    if arr.shape == (4, 4) and np.all(np.isfinite(arr)):
        rot = arr[:3, :3]
        if np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) and np.linalg.det(rot) > 0:
            return pin.SE3(rot.copy(), arr[:3, 3].copy())
    raise GraspError(f"{what}: expected a pin.SE3 or a 4x4 homogeneous transform, got "
                     f"{placement!r}")


@dataclass(frozen=True)
class Grasp:
    """How two hands hold an object.

    Attributes:
        frames: The two grasping frames (usually the arms' endpoints), e.g.
            ``("left_tip", "right_tip")``. Results list the hands in this order.
        placements: Placement of each grasping frame in the object frame
            (``object_M_hand``): where the hand holds the object. For a point grasp
            only the translation (the held point) matters.
        kinds: ``"rigid"`` or ``"point"`` per hand (see :data:`GRASP_KINDS`).

    Raises:
        GraspError: Not two distinct frames, unknown kinds, or bad placements.
    """

    frames: tuple[str, str]
    placements: tuple[pin.SE3, pin.SE3]
    kinds: tuple[str, str] = ("rigid", "rigid")

    def __post_init__(self) -> None:
        frames = tuple(self.frames) if not isinstance(self.frames, str) else (self.frames,)
        if len(frames) != 2 or not all(isinstance(f, str) for f in frames):
            raise GraspError(f"a grasp needs two frame names, got {self.frames!r}")
        if frames[0] == frames[1]:
            raise GraspError(f"both hands grasp with frame '{frames[0]}'; the two grasp "
                             "frames must differ")
        kinds = (self.kinds,) * 2 if isinstance(self.kinds, str) else tuple(self.kinds)
        if len(kinds) != 2 or any(k not in GRASP_KINDS for k in kinds):
            raise GraspError(f"grasp kinds must be two of {', '.join(GRASP_KINDS)}; got "
                             f"{self.kinds!r}")
        placements = tuple(self.placements)
        if len(placements) != 2:
            raise GraspError(f"a grasp needs two placements, got {len(placements)}")
        placements = tuple(_se3(p, f"placement of '{f}' in the object frame")
                           for p, f in zip(placements, frames, strict=True))
        object.__setattr__(self, "frames", frames)
        object.__setattr__(self, "kinds", kinds)
        object.__setattr__(self, "placements", placements)

    @classmethod
    def at_configuration(cls, robot: Robot, q: object, frames: Sequence[str] | None = None,
                         kinds: Sequence[str] | str | None = None,
                         object_pose: pin.SE3 | Sequence[float] | None = None) -> Grasp:
        """The grasp of an object where the hands are at configuration ``q``.

        Args:
            robot: The robot.
            q: Robot configuration at grasp time (robot.nq,).
            frames: Grasping frames; default the first two arms' endpoints.
            kinds: Grasp kind(s); default ``"point"`` for a planar robot (two-link
                arms control their endpoint positions only, the object turns about
                them) and ``"rigid"`` otherwise.
            object_pose: Object frame in the world: a ``pin.SE3``, or ``(x, y,
                theta)`` [m, rad] for a planar robot. Default: at the midpoint of the
                two grasping frames, with the robot body's orientation.

        Raises:
            GraspError: Fewer than two arms, or bad kinds.
            FrameNotFoundError: A grasping frame does not exist.
        """
        if frames is None:
            if len(robot.arms) < 2:
                raise GraspError(f"robot '{robot.name}' has {len(robot.arms)} arm(s); a "
                                 "cooperative grasp needs two")
            frames = (robot.arms[0].endpoint, robot.arms[1].endpoint)
        frames = tuple(frames)
        if len(frames) != 2:
            raise GraspError(f"a grasp needs two frame names, got {frames!r}")
        if kinds is None:
            kinds = "point" if robot.base == "planar" else "rigid"
        hands = [robot.frame_placement(q, f) for f in frames]
        if object_pose is None:
            body = robot.body_pose(q) if robot.base != "fixed" else pin.SE3.Identity()
            world_object = pin.SE3(body.rotation,
                                   0.5 * (hands[0].translation + hands[1].translation))
        elif isinstance(object_pose, pin.SE3):
            world_object = object_pose.copy()
        else:
            arr = np.asarray(object_pose, dtype=float).reshape(-1)
            if robot.base != "planar" or arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise GraspError("object_pose: a pin.SE3, or (x, y, theta) for a planar "
                                 f"robot; got {object_pose!r}")
            world_object = pin.SE3(pin.utils.rotate("z", arr[2]), np.r_[arr[:2], 0.0])
        object_world = world_object.inverse()
        placements = (object_world * hands[0], object_world * hands[1])
        return cls((frames[0], frames[1]), placements, kinds)  # type: ignore[arg-type]


