"""The compiled loop's forward dynamics (src/native/tree.cpp) is pinocchio.aba's, to round-off."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import ffct
from ffct import _native, catalog
from ffct.catalog import example_robot_urdf, urdf_dir

pytestmark = [pytest.mark.skipif(not _native.available, reason="no compiled step"),
              pytest.mark.filterwarnings("ignore::ffct.FfctWarning")]


def robots():
    out = {n: catalog.load(n) for n in catalog.names()}
    for name in ("ur5", "kinova", "talos_arm"):  # RUBZ (continuous) and RX joints
        out[name] = ffct.load_robot(example_robot_urdf(name))
    out["fixed"] = ffct.load_robot(urdf_dir() / "planar_two_arm.urdf", base="fixed")
    return out


def with_extras():
    """A tree of every joint kind the kernel knows, with armature and gravity.

    Unaligned, prismatic and unbounded joints on a free-flyer: the terms it must not drop.
    """
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.1, -0.2, -9.81, 0.0, 0.0, 0.0]))
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, pin.Inertia.Random(), pin.SE3.Identity())
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    joints = [pin.JointModelRevoluteUnaligned(*axis), pin.JointModelPrismaticUnaligned(*axis),
              pin.JointModelRUBY(), pin.JointModelPX(), pin.JointModelRUBZ(), pin.JointModelRX()]
    parent = root
    for k, joint in enumerate(joints):
        parent = model.addJoint(parent if k % 3 else root, joint, pin.SE3.Random(), f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    model.armature[:] = np.linspace(0.0, 0.05, model.nv)
    return model


def unrotated(root, armature):
    """A root, then revolute joints about x, y and z placed without rotation.

    A chain and a branch of them, bounded and not (the kernel's shortcut for them), with
    a prismatic joint and a revolute one placed with a rotation between them.
    ``armature``: on every joint (the free root's shortcut is then off).
    """
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, 0.3, -9.81, 0.0, 0.0, 0.0]))
    rng = np.random.default_rng(7)
    base = model.addJoint(0, root, pin.SE3.Identity(), "root")
    model.appendBodyToJoint(base, pin.Inertia.Random(), pin.SE3.Identity())
    joints = [pin.JointModelRX(), pin.JointModelRUBY(), pin.JointModelRZ(), pin.JointModelPY(),
              pin.JointModelRUBX(), pin.JointModelRY(), pin.JointModelRUBZ()]
    parent = base
    for k, joint in enumerate(joints):
        turned = k in (3, 4)  # the prismatic joint and the next one: a rotated placement
        placement = pin.SE3.Random() if turned else pin.SE3(np.eye(3), rng.standard_normal(3))
        parent = model.addJoint(base if k == 5 else parent, joint, placement, f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    if armature:
        model.armature[:] = np.linspace(0.01, 0.05, model.nv)
    return model


@pytest.mark.parametrize("root", ["free-flyer", "planar"])
@pytest.mark.parametrize("armature", [False, True])
def test_unrotated_placements_and_either_root(root, armature):
    joint = pin.JointModelFreeFlyer() if root == "free-flyer" else pin.JointModelPlanar()
    model = unrotated(joint, armature)
    data = model.createData()
    rng = np.random.default_rng(3)
    for q, v, tau in states(model, 25, rng):
        ref = pin.aba(model, data, q, v, tau, pin.Convention.WORLD)
        got = np.array(_native._ext.tree_aba(model, q, v, tau))
        mass = pin.crba(model, data, q)
        cond = np.linalg.cond(np.triu(mass) + np.triu(mass, 1).T)
        assert np.abs(got - ref).max() <= 1e-15 * cond * max(1.0, np.abs(ref).max())


def states(model, n, rng):
    for _ in range(n):
        q = pin.integrate(model, pin.neutral(model), rng.standard_normal(model.nv))
        yield q, rng.standard_normal(model.nv), rng.standard_normal(model.nv)


@pytest.mark.parametrize("name", sorted(robots()))
def test_the_tree_kernel_is_pinocchios_aba(name):
    model = robots()[name].model
    data = model.createData()
    rng = np.random.default_rng(1)
    for q, v, tau in states(model, 25, rng):
        ref = pin.aba(model, data, q, v, tau, pin.Convention.WORLD)
        got = np.array(_native._ext.tree_aba(model, q, v, tau))
        # the accelerations' round-off grows with the mass matrix's condition number
        mass = pin.crba(model, data, q)
        cond = np.linalg.cond(np.triu(mass) + np.triu(mass, 1).T)
        assert np.abs(got - ref).max() <= 1e-15 * cond * max(1.0, np.abs(ref).max())


def test_every_joint_kind_armature_and_gravity():
    model = with_extras()
    data = model.createData()
    rng = np.random.default_rng(2)
    for q, v, tau in states(model, 25, rng):
        ref = pin.aba(model, data, q, v, tau, pin.Convention.WORLD)
        got = np.array(_native._ext.tree_aba(model, q, v, tau))
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def test_a_joint_it_does_not_know_goes_to_pinocchio():
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    q = pin.neutral(model)
    assert _native._ext.tree_aba(model, q, np.zeros(3), np.zeros(3)) is None
