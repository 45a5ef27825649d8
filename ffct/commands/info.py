"""``ffct info``: a readable summary of robots.

Repairs made while reading a URDF (:class:`~ffct.errors.UrdfRepairWarning`) are
printed to stderr, one ``ffct info: warning: ...`` line each.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from ffct import catalog
from ffct.cli import add_robot_arguments, command, robot_from_args
from ffct.errors import FfctWarning
from ffct.robot import Robot


def _load(name: str, args: argparse.Namespace) -> Robot:
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        robot = robot_from_args(name, args)
    for w in record:
        if issubclass(w.category, FfctWarning):
            print(f"ffct info: warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return robot


def _configure_info(p: argparse.ArgumentParser) -> None:
    add_robot_arguments(p, nargs="*")
    p.add_argument("--all", action="store_true", help="every catalog robot")


@command("info", "print a summary of robots (base, sizes, masses, arms)", _configure_info)
def _info(args: argparse.Namespace) -> int:
    targets = list(args.robot)
    if args.all or not targets:
        targets = list(catalog.names()) + [t for t in targets if t not in catalog.CATALOG]
    for i, name in enumerate(targets):
        robot = _load(name, args)
        if i:
            print()
        print(robot.summary())
        q = catalog.ready_configuration(robot)
        label = "ready" if robot.name in catalog.CATALOG else "neutral"
        for arm, p in robot.endpoint_positions(q).items():
            print(f"  {label} endpoint {arm}: ({p[0]:+.4f}, {p[1]:+.4f}, {p[2]:+.4f}) m")
    return 0
