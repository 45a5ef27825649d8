// The Python side's pin.Model (model.cpp, the only translation unit with Boost.Python).
#pragma once

#include <Python.h>

#include <pinocchio/multibody/fwd.hpp>

namespace ffct::native {

/// The pin.Model held by ``obj``; throws std::invalid_argument for anything else.
const pinocchio::Model& python_model(PyObject* obj);

}  // namespace ffct::native
