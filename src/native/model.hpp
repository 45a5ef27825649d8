// The Python side's pin.Model (model.cpp, the only translation unit with Boost.Python).
#pragma once

#include <Python.h>

#include <pinocchio/algorithm/fwd.hpp>
#include <pinocchio/multibody/fwd.hpp>

namespace ffct::native {

/// The pin.Model held by ``obj``; throws std::invalid_argument for anything else.
const pinocchio::Model& python_model(PyObject* obj);
/// The pin.RigidConstraintModel and pin.ProximalSettings of a closed-chain plant (the
/// compiled loop's, loop.cpp); std::invalid_argument for anything else.
const pinocchio::RigidConstraintModel& python_constraint(PyObject* obj);
const pinocchio::ProximalSettings& python_proximal_settings(PyObject* obj);

}  // namespace ffct::native
