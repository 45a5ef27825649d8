// Bindings of the compiled loop (loop.hpp) and of the batched calls: many control steps
// (compute_many) or many runs (run_many) in C++, on threads with the GIL released. A
// Step keeps buffers, so a thread never shares one: the caller passes one step per
// thread (compute_many) or groups of runs whose steps no other group uses (run_many).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "loop.hpp"
#include "step.hpp"

namespace nb = nanobind;

namespace ffct::native {

Step& step_of(nb::handle step);  // module.cpp: the C++ step of a Python Step

namespace {

using Array = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using ConstArray = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;

double* data(Array& a, size_t n, const char* what) {
  if (a.size() != n)
    throw nb::value_error((std::string(what) + ": expected " + std::to_string(n) +
                           " entries, got " + std::to_string(a.size()))
                              .c_str());
  return a.data();
}

const double* data(ConstArray& a, size_t n, const char* what) {
  if (a.size() != n)
    throw nb::value_error((std::string(what) + ": expected " + std::to_string(n) +
                           " entries, got " + std::to_string(a.size()))
                              .c_str());
  return a.data();
}

/// Runs fn(i) for i in [0, n) on up to ``threads`` threads (1: this one), the GIL released;
/// the first exception is rethrown here.
template <class F>
void parallel(long n, long threads, F&& fn) {
  nb::gil_scoped_release release;
  if (threads <= 1 || n <= 1) {
    for (long i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<long> next{0};
  std::exception_ptr error;
  std::mutex lock;
  std::vector<std::thread> pool;
  const long count = std::min(threads, n);
  for (long w = 0; w < count; ++w)
    pool.emplace_back([&] {
      for (long i; (i = next++) < n;) {
        try {
          fn(i);
        } catch (...) {
          std::lock_guard<std::mutex> g(lock);
          if (!error) error = std::current_exception();
        }
      }
    });
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

/// A compiled run and what it writes to (the Python arrays are kept alive here).
struct PyLoop {
  nb::object step_object, watch_object;
  Loop loop;
  std::vector<nb::object> keep;
  long rows, nq, nv, nj, monitors, watched;  // rows: the run's control instants

  PyLoop(nb::handle plant_model, nb::handle controller_model, nb::handle step,
         const LoopSpec& spec, nb::handle constraint, nb::handle prox, nb::handle watch)
      : step_object(nb::borrow(step)), watch_object(nb::borrow(watch)),
        loop(plant_model.ptr(), controller_model.ptr(), step_of(step), spec,
             constraint.is_none() ? nullptr : constraint.ptr(),
             prox.is_none() ? nullptr : prox.ptr(),
             watch.is_none() ? nullptr : &step_of(watch)),
        rows(spec.steps + 1), nq(loop.nq()), nv(loop.nv()), nj(loop.nv() - spec.body_nv),
        monitors(static_cast<long>(spec.monitors.size())),
        watched(static_cast<long>(spec.floors.size())) {
    if (!spec.divergence) {
      watched = 0;
      for (const auto& m : spec.monitors)
        if (m.reference >= 0) watched += m.watch_rotation ? 2 : 1;
    }
  }

  /// ``logs``: t, q, v, tau, tau_commanded, position, rotation, reference_position,
  /// reference_rotation, body_position, body_rotation, momentum, energy, work (row-major
  /// float64, ``capacity`` rows each).
  void start(ConstArray q0, ConstArray v0, std::vector<Array> logs, nb::object draws,
             std::vector<ConstArray> tables, double watch_condition, long capacity) {
    if (logs.size() != 14) throw nb::value_error("expected 14 log arrays");
    if (capacity < 1) throw nb::value_error("capacity: at least one row");
    const size_t n = static_cast<size_t>(capacity), steps = static_cast<size_t>(rows);
    const size_t sizes[14] = {n,         n * nq,      n * nv,       n * nj,      n * nj,
                              n * monitors * 3, n * monitors * 3, n * monitors * 3,
                              n * monitors * 3, n * 3, n * 3, n * 6, n, n};
    const char* names[14] = {"t", "q", "v", "tau", "tau_commanded", "position", "rotation",
                             "reference_position", "reference_rotation", "body_position",
                             "body_rotation", "momentum", "energy", "work"};
    double* p[14];
    for (int i = 0; i < 14; ++i) p[i] = data(logs[i], sizes[i], names[i]);
    LoopArrays a;
    a.t = p[0], a.q = p[1], a.v = p[2], a.tau = p[3], a.tau_commanded = p[4];
    a.position = p[5], a.rotation = p[6], a.reference_position = p[7];
    a.reference_rotation = p[8], a.body_position = p[9], a.body_rotation = p[10];
    a.momentum = p[11], a.energy = p[12], a.work = p[13];
    keep.clear();
    for (auto& l : logs) keep.push_back(nb::cast(l));
    const long d = loop.spec().draws;
    if (!draws.is_none()) {
      auto z = nb::cast<ConstArray>(draws);
      a.draws = data(z, steps * static_cast<size_t>(d), "draws");
      keep.push_back(draws);
    } else if (d) {
      throw nb::value_error("draws: this run's sensor needs its noise");
    }
    for (auto& tb : tables) {
      a.tables.push_back(data(tb, steps * 24, "table"));
      keep.push_back(nb::cast(tb));
    }
    loop.start(data(q0, nq, "q0"), data(v0, nv, "v0"), a, watch_condition, capacity);
  }

  int advance(long until) {
    nb::gil_scoped_release release;
    return static_cast<int>(loop.advance(until));
  }

  /// (q, v, work, pending or None, q and v of the previous step, logged rows, the
  /// divergence criterion's state) at the start of next().
  nb::tuple state() const {
    std::vector<double> q(nq), v(nv), pending(nj), qp(nq), vp(nv);
    double work;
    loop.state(q.data(), v.data(), &work);
    loop.previous(qp.data(), vp.data());
    const bool has = loop.pending(pending.data());
    return nb::make_tuple(q, v, work, has ? nb::cast(pending) : nb::none(), qp, vp,
                          loop.logged(), loop.watch_state());
  }
};

/// Each group's runs one after the other, groups on up to ``threads`` threads, every run
/// advanced to its end or its first event; returns the events in the groups' order.
std::vector<std::vector<int>> run_groups(std::vector<std::vector<PyLoop*>> groups, long threads) {
  std::vector<std::vector<int>> events(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) events[g].assign(groups[g].size(), 0);
  parallel(static_cast<long>(groups.size()), threads, [&](long g) {
    auto& group = groups[static_cast<size_t>(g)];
    for (size_t i = 0; i < group.size(); ++i)
      events[static_cast<size_t>(g)][i] = static_cast<int>(
          group[i]->loop.advance(std::numeric_limits<long>::max()));
  });
  return events;
}

/// compute() over N states: rows of q (N, nq), v (N, nv), desired (N, m) and extra
/// (N, e) or None, split in contiguous ranges over ``steps`` (one per thread). Writes
/// force, qdd (N, nv), cond, ratio (N) and, for a closed chain, wrenches (N, 12),
/// squeeze and wrench_cond (N); ok[i] is 0 where state i threw (an invalid input).
void compute_many(std::vector<nb::handle> steps, ConstArray q, ConstArray v, ConstArray desired,
                  nb::object extra, Array force, Array qdd, Array cond, Array ratio,
                  nb::object wrenches, nb::object squeeze, nb::object wrench_cond,
                  nb::ndarray<int8_t, nb::c_contig, nb::device::cpu> ok) {
  if (steps.empty()) throw nb::value_error("compute_many needs at least one step");
  std::vector<Step*> ss;
  for (auto h : steps) ss.push_back(&step_of(h));
  Step& s0 = *ss[0];
  const long nq = s0.nq(), nv = s0.nv(), m = s0.task_dim(), ne = s0.extra_dim();
  for (Step* s : ss)
    if (s->nq() != nq || s->nv() != nv || s->task_dim() != m || s->cooperative() != s0.cooperative())
      throw nb::value_error("compute_many: the steps differ");
  const long n = static_cast<long>(q.size()) / std::max(nq, 1L);
  const size_t un = static_cast<size_t>(n);
  const double* pq = data(q, un * nq, "q");
  const double* pv = data(v, un * nv, "v");
  const double* pa = data(desired, un * m, "desired_accel");
  const double* pe = nullptr;
  if (!extra.is_none()) {
    auto e = nb::cast<ConstArray>(extra);
    pe = data(e, un * ne, "extra");
  }
  double* pf = data(force, un * nv, "force");
  double* pd = data(qdd, un * nv, "qdd");
  double* pc = data(cond, un, "cond");
  double* pr = data(ratio, un, "ratio");
  if (ok.size() != un) throw nb::value_error("ok: expected N entries");
  int8_t* pok = ok.data();
  const bool coop = s0.cooperative();
  double *pw = nullptr, *psq = nullptr, *pwc = nullptr;
  if (coop) {
    auto w = nb::cast<Array>(wrenches);
    auto s = nb::cast<Array>(squeeze);
    auto c = nb::cast<Array>(wrench_cond);
    pw = data(w, un * 12, "wrenches");
    psq = data(s, un, "squeeze");
    pwc = data(c, un, "wrench_cond");
  }
  const long parts = static_cast<long>(ss.size());
  parallel(parts, parts, [&](long p) {
    Step& s = *ss[static_cast<size_t>(p)];
    const long lo = n * p / parts, hi = n * (p + 1) / parts;
    for (long i = lo; i < hi; ++i) {
      try {
        pc[i] = coop ? s.compute(pq + i * nq, pv + i * nv, pa + i * m, pe ? pe + i * ne : nullptr,
                                 pf + i * nv, pd + i * nv, pw + i * 12, psq + i, pwc + i)
                     : s.compute(pq + i * nq, pv + i * nv, pa + i * m, pe ? pe + i * ne : nullptr,
                                 pf + i * nv, pd + i * nv);
        pr[i] = s.ratio();
        pok[i] = 1;
      } catch (const std::exception&) {
        pc[i] = pr[i] = std::numeric_limits<double>::quiet_NaN();
        pok[i] = 0;
      }
    }
  });
}

}  // namespace

void bind_loop(nb::module_& m) {
  nb::class_<ReferenceSpec>(m, "ReferenceSpec")
      .def(nb::init<>())
      .def_rw("kind", &ReferenceSpec::kind)
      .def_rw("position", &ReferenceSpec::position)
      .def_rw("rotation", &ReferenceSpec::rotation)
      .def_rw("center", &ReferenceSpec::center)
      .def_rw("u", &ReferenceSpec::u)
      .def_rw("w", &ReferenceSpec::w)
      .def_rw("radius", &ReferenceSpec::radius)
      .def_rw("period", &ReferenceSpec::period)
      .def_rw("phase", &ReferenceSpec::phase)
      .def_rw("ramp", &ReferenceSpec::ramp)
      .def_rw("table", &ReferenceSpec::table);

  nb::class_<TrackSpec>(m, "TrackSpec")
      .def(nb::init<>())
      .def_rw("frame", &TrackSpec::frame)
      .def_rw("rows", &TrackSpec::rows)
      .def_rw("reference", &TrackSpec::reference);

  nb::class_<MonitorSpec>(m, "MonitorSpec")
      .def(nb::init<>())
      .def_rw("frame", &MonitorSpec::frame)
      .def_rw("reference", &MonitorSpec::reference)
      .def_rw("axes", &MonitorSpec::axes)
      .def_rw("watch_rotation", &MonitorSpec::watch_rotation);

  nb::class_<LoopSpec>(m, "LoopSpec")
      .def(nb::init<>())
      .def_rw("steps", &LoopSpec::steps)
      .def_rw("substeps", &LoopSpec::substeps)
      .def_rw("dt", &LoopSpec::dt)
      .def_rw("control_rate", &LoopSpec::control_rate)
      .def_rw("integrator", &LoopSpec::integrator)
      .def_rw("plant", &LoopSpec::plant)
      .def_rw("tree", &LoopSpec::tree)
      .def_rw("body_nv", &LoopSpec::body_nv)
      .def_rw("body_joint", &LoopSpec::body_joint)
      .def_rw("zero_torque", &LoopSpec::zero_torque)
      .def_rw("draws", &LoopSpec::draws)
      .def_rw("position_index", &LoopSpec::position_index)
      .def_rw("position_noise", &LoopSpec::position_noise)
      .def_rw("angle_noise", &LoopSpec::angle_noise)
      .def_rw("rate_noise", &LoopSpec::rate_noise)
      .def_rw("grid_steps", &LoopSpec::grid_steps)
      .def_rw("grid_offset", &LoopSpec::grid_offset)
      .def_rw("angle_body", &LoopSpec::angle_body)
      .def_rw("angle_body_start", &LoopSpec::angle_body_start)
      .def_rw("spring", &LoopSpec::spring)
      .def_rw("viscous", &LoopSpec::viscous)
      .def_rw("coulomb", &LoopSpec::coulomb)
      .def_rw("disturbance_mask", &LoopSpec::disturbance_mask)
      .def_rw("torque_limit", &LoopSpec::torque_limit)
      .def_rw("delay", &LoopSpec::delay)
      .def_rw("log_every", &LoopSpec::log_every)
      .def_rw("kp", &LoopSpec::kp)
      .def_rw("kv", &LoopSpec::kv)
      .def_rw("extra", &LoopSpec::extra)
      .def_rw("references", &LoopSpec::references)
      .def_rw("tasks", &LoopSpec::tasks)
      .def_rw("monitors", &LoopSpec::monitors)
      .def_rw("cond_limit", &LoopSpec::cond_limit)
      .def_rw("damping", &LoopSpec::damping)
      .def_rw("wrench_cond_limit", &LoopSpec::wrench_cond_limit)
      .def_rw("speed_limits", &LoopSpec::speed_limits)
      .def_rw("body_rate_limit", &LoopSpec::body_rate_limit)
      .def_rw("divergence", &LoopSpec::divergence)
      .def_rw("samples", &LoopSpec::samples)
      .def_rw("growth", &LoopSpec::growth)
      .def_rw("start", &LoopSpec::start)
      .def_rw("energy_tolerance", &LoopSpec::energy_tolerance)
      .def_rw("energy_floor", &LoopSpec::energy_floor)
      .def_rw("windows", &LoopSpec::windows)
      .def_rw("floors", &LoopSpec::floors)
      .def_rw("energy", &LoopSpec::energy);

  nb::class_<PyLoop>(m, "Loop")
      .def(nb::init<nb::handle, nb::handle, nb::handle, const LoopSpec&, nb::handle, nb::handle,
                    nb::handle>(),
           nb::arg("plant_model"), nb::arg("controller_model"), nb::arg("step"), nb::arg("spec"),
           nb::arg("constraint").none() = nb::none(), nb::arg("prox").none() = nb::none(),
           nb::arg("watch").none() = nb::none())
      .def("start", &PyLoop::start, nb::arg("q0"), nb::arg("v0"), nb::arg("logs"),
           nb::arg("draws").none(), nb::arg("tables"), nb::arg("watch_condition"),
           nb::arg("capacity"))
      .def("advance", &PyLoop::advance, nb::arg("until"))
      .def("state", &PyLoop::state)
      .def("profile", [](PyLoop& l, bool on) { l.loop.profile(on); }, nb::arg("on"))
      .def("timings", [](const PyLoop& l) { return l.loop.timings(); })
      .def_prop_ro("next", [](const PyLoop& l) { return l.loop.next(); })
      .def_prop_ro("logged", [](const PyLoop& l) { return l.loop.logged(); })
      .def_prop_ro("watched", [](const PyLoop& l) { return l.watched; });

  m.def("run_groups", &run_groups, nb::arg("groups"), nb::arg("threads"));
  m.def(
      "tree_aba",
      [](nb::handle model, ConstArray q, ConstArray v, ConstArray tau) -> nb::object {
        std::vector<double> qdd(v.size());
        if (!tree_aba(model.ptr(), q.data(), v.data(), tau.data(), qdd.data())) return nb::none();
        return nb::cast(qdd);
      },
      nb::arg("model"), nb::arg("q"), nb::arg("v"), nb::arg("tau"));
  m.def(
      "time_forward_dynamics",
      [](nb::handle model, ConstArray q, ConstArray v, ConstArray tau, long n, bool tree) {
        return time_forward_dynamics(model.ptr(), q.data(), v.data(), tau.data(), n, tree);
      },
      nb::arg("model"), nb::arg("q"), nb::arg("v"), nb::arg("tau"), nb::arg("n"),
      nb::arg("tree"));
  m.def("compute_many", &compute_many, nb::arg("steps"), nb::arg("q"), nb::arg("v"),
        nb::arg("desired"), nb::arg("extra").none(), nb::arg("force"), nb::arg("qdd"),
        nb::arg("cond"), nb::arg("ratio"), nb::arg("wrenches").none(),
        nb::arg("squeeze").none(), nb::arg("wrench_cond").none(), nb::arg("ok"));
}

}  // namespace ffct::native
