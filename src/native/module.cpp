// Python bindings of the compiled step (nanobind). The hot path, Step.compute, reads
// and allocates its numpy arrays through numpy's C API: nanobind's and pybind11's
// ndarray casters cost 100-150 ns per array here, the C API about 10 (measured;
// see ffct/_native.py).
#include "step.hpp"

#include <nanobind/nanobind.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include <string>

namespace nb = nanobind;
using ffct::native::Step;
using ffct::native::StepSpec;
using ffct::native::TaskSpec;

namespace {

/// Data of a float64, 1-D, C-contiguous numpy array of n entries, or throw.
const double* input(nb::handle h, npy_intp n, const char* what) {
  PyObject* o = h.ptr();
  if (PyArray_Check(o)) {
    auto* a = reinterpret_cast<PyArrayObject*>(o);
    if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == 1 && PyArray_IS_C_CONTIGUOUS(a)) {
      if (PyArray_DIM(a, 0) == n) return static_cast<const double*>(PyArray_DATA(a));
      throw nb::value_error((std::string(what) + ": expected " + std::to_string(n) +
                             " entries, got " + std::to_string(PyArray_DIM(a, 0)))
                                .c_str());
    }
  }
  throw nb::type_error((std::string(what) + ": expected a contiguous 1-D float64 array").c_str());
}

/// A new float64 array of n entries and its data.
nb::object output(npy_intp n, double** data) {
  PyObject* o = PyArray_SimpleNew(1, &n, NPY_DOUBLE);
  if (!o) throw nb::python_error();
  *data = static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(o)));
  return nb::steal(o);
}

struct PyStep {
  Step step;
  npy_intp nq, nv, m, nextra;
  PyStep(nb::handle model, const StepSpec& spec)
      : step(model.ptr(), spec), nq(step.nq()), nv(step.nv()), m(step.task_dim()),
        nextra(spec.controller == "full-order" ? spec.momentum_rows.size() : spec.body_nv) {}

  /// (force, qdd, cond): one control step.
  nb::tuple compute(nb::handle q, nb::handle v, nb::handle desired, nb::handle extra) {
    const double* pq = input(q, nq, "q");
    const double* pv = input(v, nv, "v");
    const double* pa = input(desired, m, "desired_accel");
    const double* pe = extra.is_none() ? nullptr : input(extra, nextra, "extra");
    double *force, *qdd;
    nb::object f = output(nv, &force), a = output(nv, &qdd);
    const double cond = step.compute(pq, pv, pa, pe, force, qdd);
    return nb::make_tuple(f, a, cond);
  }

  double time_compute(nb::handle q, nb::handle v, nb::handle desired, nb::handle extra, long n) {
    const double* pe = extra.is_none() ? nullptr : input(extra, nextra, "extra");
    return step.time_compute(input(q, nq, "q"), input(v, nv, "v"),
                             input(desired, m, "desired_accel"), pe, n);
  }

  double time_floor(const std::string& which, nb::handle q, nb::handle v, long n) {
    return step.time_floor(which, input(q, nq, "q"), input(v, nv, "v"), n);
  }

  nb::object rnea(nb::handle q, nb::handle v, nb::handle a) {
    double* tau;
    nb::object out = output(nv, &tau);
    step.rnea(input(q, nq, "q"), input(v, nv, "v"), input(a, nv, "a"), tau);
    return out;
  }

  nb::object crba(nb::handle q) {
    npy_intp dims[2] = {nv, nv};
    PyObject* o = PyArray_New(&PyArray_Type, 2, dims, NPY_DOUBLE, nullptr, nullptr, 0,
                              NPY_ARRAY_F_CONTIGUOUS, nullptr);
    if (!o) throw nb::python_error();
    step.crba(input(q, nq, "q"),
              static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(o))));
    return nb::steal(o);
  }
};

int init_numpy() {
  import_array1(-1);
  return 0;
}

}  // namespace

NB_MODULE(_native_ext, m) {
  if (init_numpy() < 0) throw nb::python_error();
  m.doc() = "ffct's compiled control step (kinematics, rows, solve, RNEA in one call)";
  m.attr("PINOCCHIO_VERSION") = FFCT_PINOCCHIO_VERSION;

  nb::class_<TaskSpec>(m, "TaskSpec")
      .def(nb::init<>())
      .def_rw("frame_id", &TaskSpec::frame_id)
      .def_rw("rows", &TaskSpec::rows);

  nb::class_<StepSpec>(m, "StepSpec")
      .def(nb::init<>())
      .def_rw("controller", &StepSpec::controller)
      .def_rw("method", &StepSpec::method)
      .def_rw("body_nv", &StepSpec::body_nv)
      .def_rw("tasks", &StepSpec::tasks)
      .def_rw("momentum_rows", &StepSpec::momentum_rows)
      .def_rw("damping", &StepSpec::damping)
      .def_rw("kp", &StepSpec::kp)
      .def_rw("kv", &StepSpec::kv)
      .def_rw("q_ref", &StepSpec::q_ref)
      .def_rw("split_arms", &StepSpec::split_arms)
      .def_rw("neglect_body_velocity", &StepSpec::neglect_body_velocity);

  nb::class_<PyStep>(m, "Step")
      .def(nb::init<nb::handle, const StepSpec&>(), nb::arg("model"), nb::arg("spec"))
      .def("compute", &PyStep::compute, nb::arg("q"), nb::arg("v"), nb::arg("desired"),
           nb::arg("extra").none() = nb::none())
      .def("time_compute", &PyStep::time_compute, nb::arg("q"), nb::arg("v"),
           nb::arg("desired"), nb::arg("extra").none(), nb::arg("n"))
      .def("time_floor", &PyStep::time_floor, nb::arg("which"), nb::arg("q"), nb::arg("v"),
           nb::arg("n"))
      .def("rnea", &PyStep::rnea)
      .def("crba", &PyStep::crba)
      .def("inertias_and_placements",
           [](const PyStep& s) { return s.step.inertias_and_placements(); })
      .def_prop_ro("solver", [](const PyStep& s) { return s.step.solver(); })
      .def_prop_ro("nq", [](const PyStep& s) { return s.nq; })
      .def_prop_ro("nv", [](const PyStep& s) { return s.nv; })
      .def_prop_ro("task_dim", [](const PyStep& s) { return s.m; });
}
