// One law, one control cycle at a time: the real-time runner's native law.
//
// toolkit.realtime.run_loop calls a controller once a cycle, compute(t, q,
// v, q_d, v_d, a_d) then advance(dt, applied) after the write. CycleLaw is
// that pair for the laws of laws.hpp (the same LawCore the closed loop runs),
// holding its own model and data, the law's state and the inputs held over
// the period. It runs no Python, so no other Python thread can take the GIL
// in the middle of it: a cycle's law costs the same whatever those threads
// do. By default it keeps the GIL for its few microseconds; with release_gil
// it releases it, which lets other threads run meanwhile but makes the
// cycle wait for the GIL again afterwards (up to sys.getswitchinterval(),
// 5 ms, behind a busy thread: docs/deploy.md). The Python side
// (toolkit/sim/native_law.py) makes one from a toolkit Controller, checks
// what this refuses and raises the Python law's exceptions.

#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <pinocchio/serialization/model.hpp>

#include "laws.hpp"

namespace smc {

namespace nb = nanobind;

using CycleIn = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using CycleOut = nb::ndarray<double, nb::c_contig, nb::device::cpu>;

// What CycleLaw::compute returns besides a joint whose bound was left (>= 0).
enum CycleStatus : int { CYCLE_OK = -1, CYCLE_BAD_INPUT = -2 };

class CycleLaw {
 public:
  // model_text: Model::saveToString of the law's model (q in R^nv);
  // gains (P, nv) in toolkit/sim/native.py's GAINS order; inv_phi (nv,);
  // observer (nv,) the observer's L, or empty for none.
  CycleLaw(const std::string& model_text, int law, int switching, CycleIn gains,
           CycleIn inv_phi, double exponent, double t0, CycleIn observer)
      : t0_(t0) {
    model_.loadFromString(model_text);
    data_ = Data(model_);
    const int nv = model_.nv;
    if (law < SMC || law > ISMC) throw std::invalid_argument("unknown law");
    if (switching < SIGN || switching > TANH) throw std::invalid_argument("unknown switching");
    if (model_.nq != nv) throw std::invalid_argument("the native law needs q in R^nv");
    const size_t need = static_cast<size_t>(kGainCounts[law]) * nv;
    if (gains.size() != need) throw std::invalid_argument("gains must be (P, nv) with the law's P");
    if (inv_phi.size() != static_cast<size_t>(nv)) throw std::invalid_argument("inv_phi must be (nv,)");
    if (observer.size() != 0 && observer.size() != static_cast<size_t>(nv))
      throw std::invalid_argument("the observer gain must be (nv,) or empty");
    gains_.assign(gains.data(), gains.data() + gains.size());
    inv_phi_.assign(inv_phi.data(), inv_phi.data() + nv);
    observer_.assign(observer.data(), observer.data() + observer.size());
    LawParams p;
    p.law = law;
    p.switching = switching;
    p.nv = nv;
    p.gains = gains_.data();
    p.inv_phi = inv_phi_.data();
    p.exponent = exponent;
    p.observer = observer_.empty() ? nullptr : observer_.data();
    core_.bind(p);
    q_.setZero(nv); v_.setZero(nv); ad_.setZero(nv); tau_.setZero(nv);
    saved_ = Saved{Vec::Zero(nv), Vec::Zero(nv), Vec::Zero(nv), Vec::Zero(nv)};
  }

  int nv() const { return model_.nv; }
  double t0() const { return t0_; }
  bool stateful() const { return core_.stateful(); }
  bool bounded() const { return core_.bounded(); }
  bool has_state() const { return has_state_; }
  // Release the GIL in compute and advance (default: hold it).
  bool release_gil = false;

  // Controller.start(t0): the law's clock starts at t0, its state is dropped.
  void start(double t0) {
    t0_ = t0;
    has_state_ = held_ = false;
  }

  // Controller.compute: tau, s (and bound, for a bounded law) written; returns
  // CYCLE_OK, the joint whose error left its bound, or CYCLE_BAD_INPUT (a
  // shape, a non-finite t, q or v, or t before t0: the caller raises).
  int compute(double t, CycleIn q, CycleIn v, CycleIn qd, CycleIn vd, CycleIn ad,
              CycleOut tau, CycleOut s, CycleOut bound) {
    const size_t nv = static_cast<size_t>(model_.nv);
    if (q.size() != nv || v.size() != nv || qd.size() != nv || vd.size() != nv ||
        ad.size() != nv || tau.size() != nv || s.size() != nv ||
        bound.size() != (core_.bounded() ? nv : 0))
      return CYCLE_BAD_INPUT;
    std::optional<nb::gil_scoped_release> unlocked;
    if (release_gil) unlocked.emplace();
    return evaluate(t, q.data(), v.data(), qd.data(), vd.data(), ad.data(), tau.data(),
                    s.data(), bound.data());
  }

  // Controller.advance(dt, applied): the state over one hold of dt from the
  // last compute's inputs; `applied` the torque the actuators gave (empty:
  // the law's own). A no-op for a stateless law or without a compute since.
  void advance(double dt, CycleIn applied) {
    const int nv = model_.nv;
    if (applied.size() != 0 && applied.size() != static_cast<size_t>(nv))
      throw std::invalid_argument("applied must be (nv,) or empty");
    if (!held_) return;
    std::optional<nb::gil_scoped_release> unlocked;
    if (release_gil) unlocked.emplace();
    bool lost = false;
    if (applied.size() != 0) {
      const double* x = applied.data();
      bool clipped = false;  // Controller.shortfall: any applied != the law's torque
      for (int i = 0; i < nv; ++i) clipped = clipped || x[i] != tau_[i];
      if (clipped && core_.uses_shortfall()) {
        const Eigen::Map<const Vec> given(x, nv);
        const CRef qc(q_), vc(v_), tc(given);
        core_.shortfall(model_, data_, qc, vc, tc);
        lost = true;
      }
    }
    core_.next_state(dt, ad_.data(), lost);
    held_ = false;
  }

  // The state's fields, (F, nv): the law's (STA, ASMC, ISMC), then the
  // observer's z; none before the first compute.
  std::vector<std::vector<double>> state() const {
    std::vector<std::vector<double>> fields;
    if (!has_state_) return fields;
    if (core_.law_state()) fields.emplace_back(core_.z.data(), core_.z.data() + model_.nv);
    if (core_.observed()) fields.emplace_back(core_.zd.data(), core_.zd.data() + model_.nv);
    return fields;
  }

  // Set the state's fields (as state() gives them); none: drop it.
  void set_state(const std::vector<std::vector<double>>& fields) {
    const size_t nv = static_cast<size_t>(model_.nv);
    const size_t need = (core_.law_state() ? 1 : 0) + (core_.observed() ? 1 : 0);
    if (fields.empty()) {
      has_state_ = held_ = false;
      return;
    }
    if (fields.size() != need) throw std::invalid_argument("the state has other fields");
    for (const auto& f : fields)
      if (f.size() != nv) throw std::invalid_argument("a state field must be (nv,)");
    size_t j = 0;
    if (core_.law_state()) core_.z = Eigen::Map<const Vec>(fields[j++].data(), model_.nv);
    if (core_.observed()) core_.zd = Eigen::Map<const Vec>(fields[j].data(), model_.nv);
    has_state_ = true;
    held_ = false;
  }

 private:
  int evaluate(double t, const double* q, const double* v, const double* qd,
               const double* vd, const double* ad, double* tau, double* s, double* bound) {
    const int nv = model_.nv;
    // Controller._validated: finite t >= t0, finite q and v.
    if (!(std::isfinite(t) && t >= t0_)) return CYCLE_BAD_INPUT;
    for (int i = 0; i < nv; ++i)
      if (!std::isfinite(q[i]) || !std::isfinite(v[i])) return CYCLE_BAD_INPUT;
    if (held_) {  // a compute without advance since: keep what advance would use
      saved_.e = core_.e; saved_.de = core_.de; saved_.s = core_.s; saved_.a = core_.a;
    }
    for (int i = 0; i < nv; ++i) {
      core_.e[i] = q[i] - qd[i];
      core_.de[i] = v[i] - vd[i];
    }
    if (core_.stateful() && !has_state_) {
      core_.initial_state();
      has_state_ = true;
    }
    const int bad = core_.acceleration(t - t0_, ad);
    if (core_.bounded()) std::copy(core_.bound.data(), core_.bound.data() + nv, bound);
    if (bad >= 0) {  // the Python law raises before holding anything new
      if (held_) {
        core_.e = saved_.e; core_.de = saved_.de; core_.s = saved_.s; core_.a = saved_.a;
      }
      return bad;
    }
    const Eigen::Map<const Vec> qm(q, nv), vm(v, nv);
    const CRef qc(qm), vc(vm);
    const Vec& torque = core_.torque(model_, data_, qc, vc);
    std::copy(torque.data(), torque.data() + nv, tau);
    std::copy(core_.s.data(), core_.s.data() + nv, s);
    if (core_.stateful()) {  // Held: q, v, a_d and the law's torque
      q_ = qm; v_ = vm; tau_ = torque;
      for (int i = 0; i < nv; ++i) ad_[i] = ad[i];
      held_ = true;
    }
    return CYCLE_OK;
  }

  struct Saved {
    Vec e, de, s, a;
  };

  Model model_;
  Data data_;
  std::vector<double> gains_, inv_phi_, observer_;
  LawCore core_;
  double t0_;
  bool has_state_ = false, held_ = false;
  Vec q_, v_, ad_, tau_;
  Saved saved_;
};

inline void bind_cycle_law(nb::module_& m) {
  // A law kept in a module-level name outlives the interpreter's teardown of
  // the extension; that is no leak worth a screenful at exit.
  nb::set_leak_warnings(false);
  nb::class_<CycleLaw>(m, "CycleLaw",
                       "One law, one control cycle at a time (the real-time runner's).")
      .def(nb::init<const std::string&, int, int, CycleIn, CycleIn, double, double, CycleIn>())
      .def("compute", &CycleLaw::compute,
           "tau, s, bound written; -1, the joint whose bound was left, or -2 (bad input).")
      .def("advance", &CycleLaw::advance, "The state over one hold of dt.")
      .def("start", &CycleLaw::start, "The law's clock starts at t0; its state is dropped.")
      .def("state", &CycleLaw::state, "The state's fields, (F, nv); none before a compute.")
      .def("set_state", &CycleLaw::set_state, "Set the state's fields; none drops it.")
      .def_prop_ro("nv", &CycleLaw::nv)
      .def_prop_ro("t0", &CycleLaw::t0)
      .def_prop_ro("stateful", &CycleLaw::stateful)
      .def_prop_ro("bounded", &CycleLaw::bounded)
      .def_prop_ro("has_state", &CycleLaw::has_state)
      .def_rw("release_gil", &CycleLaw::release_gil);
}

}  // namespace smc
