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
using ffct::native::BlockSpec;
using ffct::native::RowSpec;
using ffct::native::Step;
using ffct::native::StepSpec;
using ffct::native::WrenchSpec;

namespace {

/// A 1-D float64 input of n entries: a contiguous float64 array is read in place, any
/// other array-like converted (``keep`` holds the copy).
const double* input(nb::handle h, npy_intp n, const char* what, nb::object& keep) {
  PyObject* o = h.ptr();
  auto* a = reinterpret_cast<PyArrayObject*>(o);
  if (!(PyArray_Check(o) && PyArray_TYPE(a) == NPY_DOUBLE && PyArray_IS_C_CONTIGUOUS(a))) {
    PyObject* c = PyArray_FROMANY(o, NPY_DOUBLE, 0, 0, NPY_ARRAY_IN_ARRAY);
    if (!c) {
      PyErr_Clear();
      throw nb::type_error((std::string(what) + ": expected numbers").c_str());
    }
    keep = nb::steal(c);
    a = reinterpret_cast<PyArrayObject*>(c);
  }
  if (PyArray_NDIM(a) != 1 || PyArray_DIM(a, 0) != n)
    throw nb::value_error((std::string(what) + ": expected " + std::to_string(n) +
                           " entries, got shape (" +
                           (PyArray_NDIM(a) == 1 ? std::to_string(PyArray_DIM(a, 0)) + ",)"
                                                 : std::to_string(PyArray_NDIM(a)) + "-D)"))
                              .c_str());
  return static_cast<const double*>(PyArray_DATA(a));
}

/// A new float64 array of the given shape and its data.
nb::object output(int ndim, npy_intp* dims, double** data) {
  PyObject* o = PyArray_SimpleNew(ndim, dims, NPY_DOUBLE);
  if (!o) throw nb::python_error();
  *data = static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(o)));
  return nb::steal(o);
}

struct PyStep {
  Step step;
  npy_intp nq, nv, m, nextra;
  PyStep(nb::handle model, const StepSpec& spec)
      : step(model.ptr(), spec), nq(step.nq()), nv(step.nv()), m(step.task_dim()),
        nextra(step.extra_dim()) {}

  const double* extra_input(nb::handle extra, nb::object& keep) const {
    if (extra.is_none()) return nullptr;
    if (!nextra) {  // e.g. the body acceleration of a fixed base: no entries
      input(extra, 0, "extra", keep);
      return nullptr;
    }
    return input(extra, nextra, "extra", keep);
  }

  /// (force, qdd, cond, ratio), and for a closed chain (force, qdd, cond, grasp
  /// wrenches, squeeze, wrench cond, ratio); ratio: the arm-inertia ratio (NaN: none).
  nb::tuple compute(nb::handle q, nb::handle v, nb::handle desired, nb::handle extra) {
    nb::object kq, kv, ka, ke;
    const double* pq = input(q, nq, "q", kq);
    const double* pv = input(v, nv, "v", kv);
    const double* pa = input(desired, m, "desired_accel", ka);
    const double* pe = extra_input(extra, ke);
    double *force, *qdd;
    nb::object f = output(1, &nv, &force), a = output(1, &nv, &qdd);
    if (!step.cooperative()) {
      const double cond = step.compute(pq, pv, pa, pe, force, qdd);
      return nb::make_tuple(f, a, cond, step.ratio());
    }
    npy_intp dims[2] = {2, 6};
    double *wrenches, squeeze, wcond;
    nb::object w = output(2, dims, &wrenches);
    const double cond = step.compute(pq, pv, pa, pe, force, qdd, wrenches, &squeeze, &wcond);
    return nb::make_tuple(f, a, cond, w, squeeze, wcond, step.ratio());
  }

  double time_compute(nb::handle q, nb::handle v, nb::handle desired, nb::handle extra, long n) {
    nb::object kq, kv, ka, ke;
    const double* pe = extra_input(extra, ke);
    return step.time_compute(input(q, nq, "q", kq), input(v, nv, "v", kv),
                             input(desired, m, "desired_accel", ka), pe, n);
  }

  std::vector<double> time_stages(nb::handle q, nb::handle v, nb::handle desired,
                                  nb::handle extra, long n) {
    nb::object kq, kv, ka, ke;
    const double* pe = extra_input(extra, ke);
    return step.time_stages(input(q, nq, "q", kq), input(v, nv, "v", kv),
                            input(desired, m, "desired_accel", ka), pe, n);
  }

  double time_floor(nb::handle q, nb::handle v, long n) {
    nb::object kq, kv;
    return step.time_floor(input(q, nq, "q", kq), input(v, nv, "v", kv), n);
  }

  nb::object rnea(nb::handle q, nb::handle v, nb::handle a) {
    nb::object kq, kv, ka;
    double* tau;
    nb::object out = output(1, &nv, &tau);
    step.rnea(input(q, nq, "q", kq), input(v, nv, "v", kv), input(a, nv, "a", ka), tau);
    return out;
  }

  nb::object crba(nb::handle q) {
    nb::object kq;
    npy_intp dims[2] = {nv, nv};
    PyObject* o = PyArray_New(&PyArray_Type, 2, dims, NPY_DOUBLE, nullptr, nullptr, 0,
                              NPY_ARRAY_F_CONTIGUOUS, nullptr);
    if (!o) throw nb::python_error();
    step.crba(input(q, nq, "q", kq),
              static_cast<double*>(PyArray_DATA(reinterpret_cast<PyArrayObject*>(o))));
    return nb::steal(o);
  }
};

int init_numpy() {
  import_array1(-1);
  return 0;
}

}  // namespace

namespace ffct::native {
/// The C++ step of a Python ``Step`` (the compiled loop and the batched calls, batch.cpp).
Step& step_of(nb::handle step) { return nb::cast<PyStep&>(step).step; }
void bind_loop(nb::module_& m);  // batch.cpp
}  // namespace ffct::native

NB_MODULE(_native_ext, m) {
  if (init_numpy() < 0) throw nb::python_error();
  m.doc() = "ffct's compiled control step (kinematics, rows, solve, RNEA in one call)";
  m.attr("PINOCCHIO_VERSION") = FFCT_PINOCCHIO_VERSION;

  nb::class_<RowSpec>(m, "RowSpec")
      .def(nb::init<>())
      .def_rw("kind", &RowSpec::kind)
      .def_rw("frame", &RowSpec::frame)
      .def_rw("reference", &RowSpec::reference)
      .def_rw("rows", &RowSpec::rows);

  nb::class_<BlockSpec>(m, "BlockSpec")
      .def(nb::init<>())
      .def_rw("hard", &BlockSpec::hard)
      .def_rw("task", &BlockSpec::task)
      .def_rw("columns", &BlockSpec::columns)
      .def_rw("eliminate", &BlockSpec::eliminate)
      .def_rw("unit_weights", &BlockSpec::unit_weights)
      .def_rw("reduced_unit_weights", &BlockSpec::reduced_unit_weights)
      .def_rw("row_scale", &BlockSpec::row_scale)
      .def_rw("column_scale", &BlockSpec::column_scale)
      .def_rw("kkt_scale", &BlockSpec::kkt_scale)
      .def_rw("body_row_scale", &BlockSpec::body_row_scale)
      .def_rw("body_column_scale", &BlockSpec::body_column_scale)
      .def_rw("reduced_row_scale", &BlockSpec::reduced_row_scale)
      .def_rw("reduced_column_scale", &BlockSpec::reduced_column_scale)
      .def_rw("reduced_kkt_scale", &BlockSpec::reduced_kkt_scale);

  nb::class_<WrenchSpec>(m, "WrenchSpec")
      .def(nb::init<>())
      .def_rw("enabled", &WrenchSpec::enabled)
      .def_rw("rows", &WrenchSpec::rows)
      .def_rw("actuated", &WrenchSpec::actuated)
      .def_rw("passive", &WrenchSpec::passive)
      .def_rw("carrier", &WrenchSpec::carrier)
      .def_rw("planar", &WrenchSpec::planar)
      .def_rw("object_joint", &WrenchSpec::object_joint)
      .def_rw("inertia", &WrenchSpec::inertia)
      .def_rw("origin", &WrenchSpec::origin)
      .def_rw("hand_joints", &WrenchSpec::hand_joints)
      .def_rw("hand_points", &WrenchSpec::hand_points)
      .def_rw("equal_sharing", &WrenchSpec::equal_sharing)
      .def_rw("squeeze", &WrenchSpec::squeeze)
      .def_rw("scale", &WrenchSpec::scale);

  nb::class_<StepSpec>(m, "StepSpec")
      .def(nb::init<>())
      .def_rw("body_nv", &StepSpec::body_nv)
      .def_rw("body_joint", &StepSpec::body_joint)
      .def_rw("hard", &StepSpec::hard)
      .def_rw("tasks", &StepSpec::tasks)
      .def_rw("fixed", &StepSpec::fixed)
      .def_rw("unused", &StepSpec::unused)
      .def_rw("weights", &StepSpec::weights)
      .def_rw("blocks", &StepSpec::blocks)
      .def_rw("structured", &StepSpec::structured)
      .def_rw("method", &StepSpec::method)
      .def_rw("damping", &StepSpec::damping)
      .def_rw("kp", &StepSpec::kp)
      .def_rw("kv", &StepSpec::kv)
      .def_rw("q_ref", &StepSpec::q_ref)
      .def_rw("neglect_body_velocity", &StepSpec::neglect_body_velocity)
      .def_rw("body_motion", &StepSpec::body_motion)
      .def_rw("extra", &StepSpec::extra)
      .def_rw("cond_limit", &StepSpec::cond_limit)
      .def_rw("wrench", &StepSpec::wrench)
      .def_rw("unit_blocks", &StepSpec::unit_blocks)
      .def_rw("unit_tol", &StepSpec::unit_tol)
      .def_rw("ratio_weights", &StepSpec::ratio_weights)
      .def_rw("inertia_weighted", &StepSpec::inertia_weighted)
      .def_rw("metric_scale", &StepSpec::metric_scale);

  nb::class_<PyStep>(m, "Step")
      .def(nb::init<nb::handle, const StepSpec&>(), nb::arg("model"), nb::arg("spec"))
      .def("compute", &PyStep::compute, nb::arg("q"), nb::arg("v"), nb::arg("desired"),
           nb::arg("extra").none() = nb::none())
      .def("time_compute", &PyStep::time_compute, nb::arg("q"), nb::arg("v"),
           nb::arg("desired"), nb::arg("extra").none(), nb::arg("n"))
      .def("time_stages", &PyStep::time_stages, nb::arg("q"), nb::arg("v"),
           nb::arg("desired"), nb::arg("extra").none(), nb::arg("n"))
      .def("time_floor", &PyStep::time_floor, nb::arg("q"), nb::arg("v"), nb::arg("n"))
      .def("rnea", &PyStep::rnea)
      .def("crba", &PyStep::crba)
      .def("inertias_and_placements",
           [](const PyStep& s) { return s.step.inertias_and_placements(); })
      .def_prop_ro("solver", [](const PyStep& s) { return s.step.solver(); })
      .def_prop_ro("fallbacks", [](const PyStep& s) { return s.step.fallbacks(); })
      .def_prop_ro("cooperative", [](const PyStep& s) { return s.step.cooperative(); })
      .def_prop_ro("nq", [](const PyStep& s) { return s.nq; })
      .def_prop_ro("nv", [](const PyStep& s) { return s.nv; })
      .def_prop_ro("task_dim", [](const PyStep& s) { return s.m; })
      .def_prop_ro("extra_dim", [](const PyStep& s) { return s.nextra; });

  ffct::native::bind_loop(m);
}
