// The closed loop of toolkit/sim/loop.py, compiled against Pinocchio's C++ API.
//
// The Python loop (toolkit.sim.loop.closed_loop) and the Python laws
// (toolkit.control.smc, ftsmc, ppsmc) are the specification: every expression
// below is theirs, written in the same order of floating-point operations
// (no -ffast-math, no FMA contraction), so the native loop gives their numbers
// up to the last bits of the transcendental functions (numpy's SIMD exp, pow,
// arctanh, tanh, sin against the C library's). The laws themselves are in
// laws.hpp, shared with the real-time runner's per-cycle law (cycle_law.hpp).
//
// One call runs B independent runs (a serial run is a batch of one): each has
// its own gains, initial state, reference row, plant model, friction,
// sinusoidal disturbance, noise and torque limit. Semantics per run, as in
// Python: at t_k the law sees the (noisy) state, its torque is checked (a
// non-finite torque or a left prescribed bound stops the run at k), saturated,
// logged and held over [t_k, t_k + Ts) while the plant does `substeps` RK4
// steps on aba (vector-space RK4 of toolkit.sim.integrators); a run whose
// |v|^2 is not below MAX_SPEED^2 after a step stops at k + 1.

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <algorithm>
#include <vector>

#include <pinocchio/serialization/model.hpp>

#include "cycle_law.hpp"
#include "laws.hpp"
#include "reference.hpp"

namespace nb = nanobind;

namespace {

using smc::CRef;
using smc::Data;
using smc::LawCore;
using smc::LawParams;
using smc::Model;
using smc::Vec;
using smc::np_clip;
using smc::np_sign;
using smc::ISMC;
using smc::SMC;
using smc::STA;

// Why a run stopped (0: it did not).
enum Stop : int { NONE = 0, NONFINITE_TORQUE = 1, BOUND = 2, TOO_FAST = 3 };
enum Estimator : int { MEASURED = 0, LEVANT = 1, FILTERED = 2 };

constexpr double kMaxSpeed = 1e4;  // toolkit.sim.loop.MAX_SPEED

// Inputs may be read-only (gains, references); outputs are written.
using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using InInt = nb::ndarray<const int64_t, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using OutInt = nb::ndarray<int64_t, nb::c_contig, nb::device::cpu>;

Model load_model(const std::string& text) {
  Model model;
  model.loadFromString(text);
  return model;
}

// Everything one run needs, pointers into the caller's arrays.
struct Run {
  const double* gains;  // (P, nv): the law's per-joint gains
  const double* inv_phi;
  const double* q0;
  const double* v0;
  const double* limit;     // (nv,) or nullptr
  const double* viscous;   // (nv,) or nullptr
  const double* coulomb;   // (nv,) or nullptr
  const double* dist;      // (P, 4, nv): the disturbance's parts; or nullptr
  const int64_t* dist_kind;  // (P,): 0 none, 1 sinusoid, 2 step
  int64_t ref;             // row of the reference arrays
  int64_t plant;           // index of the plant model
  int64_t index;           // the run's row in the batch
};

struct Problem {
  int law, switching, nq, nv, count, batch, refs, substeps;
  double t0, exponent;
  const double* t;
  const double* qd;  // (K, R, nq)
  const double* vd;  // (K, R, nv)
  const double* ad;
  const double* noise_q;  // (K, B, nv) or nullptr
  const double* noise_v;
  double* q_log;  // (K, B, nq)
  double* v_log;  // (K, B, nv)
  double* tau_log;
  double* s_log;
  double* bound_log;
  int64_t* reached;  // (B,)
  int64_t* stop;     // (B,)
  int64_t* stop_joint;
  int parts;  // P, the disturbance parts per run
  double* stop_tau;  // (B, nv)
  double* stop_e;
  double* stop_v;
  double* stop_bound;
  double* state_log;  // (F, K, B, nv): the law's state field (if any), then
                      // the observer's z (if any); nullptr for no state
  bool law_state;     // the law has a state field (STA, ASMC, ISMC)
  const double* observer;  // (B, nv): the disturbance observer's gain L, or nullptr
  int estimator;          // 0: the measured v; 1: Levant; 2: filtered difference
  int levant_order;       // 1 or 2
  double levant_p0, levant_p1;  // the powers (n-i)/(n+1-i)
  const double* est;      // (B, 3, nv): Levant's k_0..k_2, or the filter's alpha
};

// One run of the loop, on its own Data (the models are shared, read-only).
class RunLoop {
 public:
  RunLoop(const Problem& p, const Model& control, const Model& plant, const Run& run)
      : p_(p), control_(control), plant_(plant), run_(run), cdata_(control),
        pdata_(plant), nv_(p.nv) {
    tau_.resize(nv_); qm_.resize(p.nq); vm_.resize(nv_);
    k1_.resize(nv_); k2_.resize(nv_); k3_.resize(nv_); k4_.resize(nv_);
    q2_.resize(p.nq); qs_.resize(p.nq); vs_.resize(nv_); qhv_.resize(p.nq);
    tin_.resize(nv_); tf_.resize(nv_); dsum_.resize(nv_);
    LawParams params;
    params.law = p.law;
    params.switching = p.switching;
    params.nv = nv_;
    params.gains = run.gains;
    params.inv_phi = run.inv_phi;
    params.exponent = p.exponent;
    params.observer = p.observer == nullptr ? nullptr : p.observer + run.index * nv_;
    law_.bind(params);
  }

  void run() {
    const int nq = p_.nq, nv = nv_, count = p_.count, B = p_.batch;
    const int64_t r = run_.index;
    Vec q = Eigen::Map<const Vec>(run_.q0, nq);
    Vec v = Eigen::Map<const Vec>(run_.v0, nv);
    const double dt = p_.t[1] - p_.t[0];
    const double h = dt / p_.substeps;
    // vector_space_rk4's constants: h/2, h, h²/4, h²/2, h²/6, h/6.
    half_ = 0.5 * h; full_ = h; quarter_sq_ = h * h / 4; half_sq_ = h * h / 2;
    sixth_sq_ = h * h / 6; sixth_ = h / 6.0;
    const double limit_sq = kMaxSpeed * kMaxSpeed;
    const int last = count - 1;
    p_.reached[r] = count;
    p_.stop[r] = NONE;
    if (p_.estimator != MEASURED) {  // reset(q0, v0)
      ez0_ = q; ez1_ = v; ez2_.setZero(nv);
    }
    const double* ek = p_.est == nullptr ? nullptr : p_.est + r * 3 * nv;
    const bool has_bound = law_.bounded();
    Vec& e = law_.e;
    Vec& de = law_.de;
    for (int k = 0; k < count; ++k) {
      const double tk = p_.t[k];
      const double* qd = p_.qd + (static_cast<int64_t>(k) * p_.refs + run_.ref) * nq;
      const double* vd = p_.vd + (static_cast<int64_t>(k) * p_.refs + run_.ref) * nv;
      const double* ad = p_.ad + (static_cast<int64_t>(k) * p_.refs + run_.ref) * nv;
      if (p_.noise_q != nullptr) {
        const double* nqk = p_.noise_q + (static_cast<int64_t>(k) * B + r) * nv;
        const double* nvk = p_.noise_v + (static_cast<int64_t>(k) * B + r) * nv;
        for (int i = 0; i < nv; ++i) {
          qm_[i] = q[i] + nqk[i];
          vm_[i] = v[i] + nvk[i];
        }
      } else {
        qm_ = q;
        vm_ = v;
      }
      if (p_.estimator == LEVANT) {
        levant(ek, dt);
      } else if (p_.estimator == FILTERED) {
        for (int i = 0; i < nv; ++i) {  // FilteredDifference.update
          const double raw = (qm_[i] - ez0_[i]) / dt;
          ez1_[i] = ez1_[i] + ek[i] * (raw - ez1_[i]);
          ez0_[i] = qm_[i];
          vm_[i] = ez1_[i];
        }
      }
      for (int i = 0; i < nv; ++i) {
        e[i] = qm_[i] - qd[i];
        de[i] = vm_[i] - vd[i];
      }
      if (k == 0) law_.initial_state();
      const int bad = law_.acceleration(tk - p_.t0, ad);
      if (bad >= 0) {  // the serial law raises BoundViolation (before logging)
        stopped(k, BOUND, bad, q, v);
        return;
      }
      const CRef qc(qm_), vc(vm_);
      tau_ = law_.torque(control_, cdata_, qc, vc);
      bool finite = true;
      for (int i = 0; i < nv; ++i) finite = finite && std::isfinite(tau_[i]);
      if (!finite) {
        stopped(k, NONFINITE_TORQUE, -1, q, v);
        return;
      }
      bool clipped = false;  // Controller.shortfall: any applied != the law's torque
      if (run_.limit != nullptr) {
        for (int i = 0; i < nv; ++i) {
          const double law_tau = tau_[i];
          tau_[i] = np_clip(law_tau, -run_.limit[i], run_.limit[i]);
          clipped = clipped || tau_[i] != law_tau;
        }
      }
      // The logs are run-major, (B, K, ·) in memory: a thread writes only its
      // own runs' cache lines, and each run's rows are contiguous.
      const int64_t row = static_cast<int64_t>(r) * count + k;
      std::copy(q.data(), q.data() + nq, p_.q_log + row * nq);
      std::copy(v.data(), v.data() + nv, p_.v_log + row * nv);
      std::copy(tau_.data(), tau_.data() + nv, p_.tau_log + row * nv);
      std::copy(law_.s.data(), law_.s.data() + nv, p_.s_log + row * nv);
      if (has_bound)
        std::copy(law_.bound.data(), law_.bound.data() + nv, p_.bound_log + row * nv);
      if (p_.state_log != nullptr) {
        const int64_t field = static_cast<int64_t>(count) * B * nv;
        double* log = p_.state_log + row * nv;
        if (p_.law_state) {
          std::copy(law_.z.data(), law_.z.data() + nv, log);
          log += field;
        }
        if (law_.observed()) std::copy(law_.zd.data(), law_.zd.data() + nv, log);
      }
      if (k == last) break;
      // The acceleration the limit took away, aba(q, v, τ_applied) - a* on the
      // law's model (Held.shortfall), for the laws that integrate what they
      // commanded: ISMC's z and the observer's z (anti-windup).
      const bool lost = clipped && law_.uses_shortfall();
      if (lost) {
        const CRef tc(tau_);
        law_.shortfall(control_, cdata_, qc, vc, tc);
      }
      law_.next_state(dt, ad, lost);  // the law's state over the same hold as tau
      advance(q, v, tk, h);
      double vv = v.dot(v);
      if (!(vv < limit_sq)) {
        v_stop_ = v;
        p_.reached[r] = k + 1;
        p_.stop[r] = TOO_FAST;
        p_.stop_joint[r] = -1;
        std::copy(v.data(), v.data() + nv, p_.stop_v + r * nv);
        return;
      }
    }
  }

 private:
  // LevantDifferentiator.update with the measured q: vm_ is its v_0.
  void levant(const double* k, double tau) {
    const double* k0 = k;
    const double* k1 = k + nv_;
    const double* k2 = k + 2 * nv_;
    for (int i = 0; i < nv_; ++i) {
      const double x0 = ez0_[i] - qm_[i];
      const double v0 = ez1_[i] - k0[i] * std::copysign(std::pow(std::fabs(x0), p_.levant_p0), x0);
      if (p_.levant_order == 1) {
        const double v1 = -k1[i] * np_sign(ez1_[i] - v0);
        ez0_[i] += tau * v0;
        ez1_[i] += tau * v1;
      } else {
        const double x1 = ez1_[i] - v0;
        const double v1 = ez2_[i] - k1[i] * std::copysign(std::pow(std::fabs(x1), p_.levant_p1), x1);
        const double v2 = -k2[i] * np_sign(ez2_[i] - v1);
        ez0_[i] += tau * v0 + (tau * tau / 2.0) * ez2_[i];
        ez1_[i] += tau * v1;
        ez2_[i] += tau * v2;
      }
      vm_[i] = v0;
    }
  }

  // Forward dynamics under tau minus friction (plants._with_friction).
  void dynamics(const Vec& q, const Vec& v, const Vec& tau, Vec& out) {
    if (run_.viscous != nullptr) {
      for (int i = 0; i < nv_; ++i)
        tf_[i] = tau[i] - (run_.viscous[i] * v[i] + run_.coulomb[i] * np_sign(v[i]));
      const CRef qc(q), vc(v), tc(tf_);
      out = pinocchio::aba(plant_, pdata_, qc, vc, tc, pinocchio::Convention::WORLD);
    } else {
      const CRef qc(q), vc(v), tc(tau);
      out = pinocchio::aba(plant_, pdata_, qc, vc, tc, pinocchio::Convention::WORLD);
    }
  }

  // integrators.vector_space_rk4, one step of h with tau held.
  void rk4(Vec& q, Vec& v, const Vec& tau) {
    const int n = nv_;
    dynamics(q, v, tau, k1_);
    for (int i = 0; i < n; ++i) { q2_[i] = q[i] + half_ * v[i]; vs_[i] = v[i] + half_ * k1_[i]; }
    dynamics(q2_, vs_, tau, k2_);
    for (int i = 0; i < n; ++i) { qs_[i] = q2_[i] + quarter_sq_ * k1_[i]; vs_[i] = v[i] + half_ * k2_[i]; }
    dynamics(qs_, vs_, tau, k3_);
    for (int i = 0; i < n; ++i) {
      qhv_[i] = q2_[i] + half_ * v[i];
      qs_[i] = qhv_[i] + half_sq_ * k2_[i];
      vs_[i] = v[i] + full_ * k3_[i];
    }
    dynamics(qs_, vs_, tau, k4_);
    for (int i = 0; i < n; ++i) {
      const double k23 = k2_[i] + k3_[i];
      const double k123 = k1_[i] + k23;
      q[i] = qhv_[i] + sixth_sq_ * k123;
      v[i] = v[i] + sixth_ * (k123 + k23 + k4_[i]);
    }
  }

  // d(t) of disturbances.Sinusoid / Step / Sum (parts added in order) into tin_.
  // Sinusoid rows: amplitude, frequency, offset, phase; Step rows: value, time.
  void disturbance(double t) {
    bool first = true;
    for (int j = 0; j < p_.parts; ++j) {
      const double* d = run_.dist + static_cast<int64_t>(j) * 4 * nv_;
      const int64_t kind = run_.dist_kind[j];
      if (kind == 0) continue;
      for (int i = 0; i < nv_; ++i) {
        double part;
        if (kind == 1) {
          const double angle = 2.0 * M_PI * d[nv_ + i] * t + d[3 * nv_ + i];
          part = d[2 * nv_ + i] + d[i] * std::sin(angle);
        } else {
          part = t >= d[nv_ + i] ? d[i] : 0.0;
        }
        dsum_[i] = first ? part : dsum_[i] + part;
      }
      first = false;
    }
    if (first) dsum_.setZero(nv_);
  }

  // PinocchioPlant.advance: substeps RK4 steps, tau + d(t + j h) held over each.
  void advance(Vec& q, Vec& v, double t, double h) {
    for (int j = 0; j < p_.substeps; ++j) {
      if (run_.dist == nullptr) {
        rk4(q, v, tau_);
      } else {
        disturbance(t + j * h);
        for (int i = 0; i < nv_; ++i) tin_[i] = tau_[i] + dsum_[i];
        rk4(q, v, tin_);
      }
    }
  }

  void stopped(int k, int why, int joint, const Vec& q, const Vec& v) {
    const int64_t r = run_.index;
    p_.reached[r] = k;
    p_.stop[r] = why;
    p_.stop_joint[r] = joint;
    std::copy(tau_.data(), tau_.data() + nv_, p_.stop_tau + r * nv_);
    std::copy(law_.e.data(), law_.e.data() + nv_, p_.stop_e + r * nv_);
    std::copy(law_.bound.data(), law_.bound.data() + nv_, p_.stop_bound + r * nv_);
    std::copy(v.data(), v.data() + nv_, p_.stop_v + r * nv_);
    (void)q;
  }

  const Problem& p_;
  const Model& control_;
  const Model& plant_;
  Run run_;
  Data cdata_, pdata_;
  int nv_;
  LawCore law_;
  double half_ = 0, full_ = 0, quarter_sq_ = 0, half_sq_ = 0, sixth_sq_ = 0, sixth_ = 0;
  Vec tau_, qm_, vm_, k1_, k2_, k3_, k4_, q2_, qs_, vs_, qhv_, tin_, tf_, v_stop_, ez0_,
      ez1_, ez2_, dsum_;
};

const double* optional(const In& a, int64_t offset) {
  return a.size() == 0 ? nullptr : a.data() + offset;
}

template <class A>
void check_size(const A& a, size_t size, const char* name) {
  if (a.size() != 0 && a.size() != size) {
    std::ostringstream msg;
    msg << name << " has " << a.size() << " values, expected " << size << " (or none)";
    throw std::invalid_argument(msg.str());
  }
}

// The whole loop for B runs; the logs are the caller's arrays.
void closed_loop(const std::string& control_model, const std::vector<std::string>& plant_models,
                 InInt plant_index, int law, int switching, In gains, In inv_phi,
                 double exponent, In t, double t0, In qd, In vd, In ad, InInt ref_index,
                 In q0, In v0, int substeps, In limit, In viscous, In coulomb, In dist,
                 InInt dist_kind, In noise_q, In noise_v, Out q_log, Out v_log, Out tau_log, Out s_log,
                 Out bound_log, OutInt reached, OutInt stop, OutInt stop_joint,
                 Out stop_tau, Out stop_e, Out stop_v, Out stop_bound, Out state_log,
                 int estimator, int levant_order, double levant_p0, double levant_p1,
                 In est, In observer, int threads) {
  if (law < SMC || law > ISMC) throw std::invalid_argument("unknown law");
  if (substeps < 1) throw std::invalid_argument("substeps must be >= 1");
  const Model control = load_model(control_model);
  std::vector<Model> plants;
  plants.reserve(plant_models.size());
  for (const auto& text : plant_models) plants.push_back(load_model(text));
  Problem p{};
  p.law = law; p.switching = switching;
  p.nq = control.nq; p.nv = control.nv;
  p.count = static_cast<int>(t.size());
  p.batch = static_cast<int>(q0.size() / static_cast<size_t>(control.nq));
  p.refs = static_cast<int>(qd.size() / (static_cast<size_t>(p.count) * control.nq));
  p.substeps = substeps; p.t0 = t0; p.exponent = exponent;
  const size_t nv = control.nv, B = p.batch, K = p.count;
  if (p.count < 2) throw std::invalid_argument("the loop needs at least two instants");
  if (control.nq != control.nv) throw std::invalid_argument("the native loop needs q in R^nv");
  for (const auto& m : plants)
    if (m.nq != control.nq || m.nv != control.nv)
      throw std::invalid_argument("a plant model has other dimensions than the controller's");
  if (plant_index.size() != B || ref_index.size() != B || v0.size() != B * nv)
    throw std::invalid_argument("per-run arrays must have B rows");
  if (inv_phi.size() != B * nv) throw std::invalid_argument("inv_phi must be (B, nv)");
  const size_t params = gains.size() / (B * nv);
  const size_t need = static_cast<size_t>(smc::kGainCounts[law]);
  if (params != need || gains.size() != B * nv * need)
    throw std::invalid_argument("gains must be (B, P, nv) with the law's P");
  check_size(limit, B * nv, "limit");
  check_size(viscous, B * nv, "viscous");
  check_size(coulomb, B * nv, "coulomb");
  const size_t parts = dist_kind.size() / (B == 0 ? 1 : B);
  if (dist_kind.size() != parts * B || dist.size() != parts * B * 4 * nv)
    throw std::invalid_argument("dist must be (B, P, 4, nv) and dist_kind (B, P)");
  check_size(noise_q, K * B * nv, "noise_q");
  check_size(noise_v, K * B * nv, "noise_v");
  if ((viscous.size() == 0) != (coulomb.size() == 0) ||
      (noise_q.size() == 0) != (noise_v.size() == 0))
    throw std::invalid_argument("viscous/coulomb and noise_q/noise_v come in pairs");
  if (vd.size() != K * p.refs * nv || ad.size() != K * p.refs * nv)
    throw std::invalid_argument("vd and ad must be (K, R, nv)");
  if (q_log.size() != K * B * nv || v_log.size() != K * B * nv || tau_log.size() != K * B * nv ||
      s_log.size() != K * B * nv || bound_log.size() != K * B * nv)
    throw std::invalid_argument("logs must be (B, K, nv), run-major");
  if (reached.size() != B || stop.size() != B || stop_joint.size() != B ||
      stop_tau.size() != B * nv || stop_e.size() != B * nv || stop_v.size() != B * nv ||
      stop_bound.size() != B * nv)
    throw std::invalid_argument("stop arrays must be (B,) and (B, nv)");
  for (size_t r = 0; r < B; ++r) {
    if (plant_index.data()[r] < 0 || static_cast<size_t>(plant_index.data()[r]) >= plants.size())
      throw std::invalid_argument("plant index out of range");
    if (ref_index.data()[r] < 0 || ref_index.data()[r] >= p.refs)
      throw std::invalid_argument("reference index out of range");
  }
  p.t = t.data(); p.qd = qd.data(); p.vd = vd.data(); p.ad = ad.data();
  p.noise_q = optional(noise_q, 0); p.noise_v = optional(noise_v, 0);
  p.q_log = q_log.data(); p.v_log = v_log.data(); p.tau_log = tau_log.data();
  p.s_log = s_log.data(); p.bound_log = bound_log.data();
  p.reached = reached.data(); p.stop = stop.data(); p.stop_joint = stop_joint.data();
  p.stop_tau = stop_tau.data(); p.stop_e = stop_e.data(); p.stop_v = stop_v.data();
  p.stop_bound = stop_bound.data();
  p.parts = static_cast<int>(parts);
  const bool law_state = law >= STA;
  const bool observed = observer.size() != 0;
  if (observed && observer.size() != B * nv)
    throw std::invalid_argument("the observer gain must be (B, nv)");
  const size_t fields = (law_state ? 1 : 0) + (observed ? 1 : 0);
  if (state_log.size() != fields * K * B * nv)
    throw std::invalid_argument("the state log must be (F, K, B, nv), F the state's fields");
  p.state_log = fields ? state_log.data() : nullptr;
  p.law_state = law_state;
  p.observer = observed ? observer.data() : nullptr;
  if (estimator < MEASURED || estimator > FILTERED) throw std::invalid_argument("estimator");
  if (estimator != MEASURED && est.size() != B * 3 * nv)
    throw std::invalid_argument("an estimator needs its (B, 3, nv) parameters");
  if (estimator == LEVANT && levant_order != 1 && levant_order != 2)
    throw std::invalid_argument("Levant's order must be 1 or 2");
  p.estimator = estimator;
  p.levant_order = levant_order;
  p.levant_p0 = levant_p0;
  p.levant_p1 = levant_p1;
  p.est = estimator == MEASURED ? nullptr : est.data();
  nb::gil_scoped_release release;
  // Runs are independent (each has its own Data; the models are read-only):
  // worker w runs r = w, w + W, ... The numbers do not depend on W.
  auto work = [&](size_t first, size_t stride) {
    for (size_t r = first; r < B; r += stride) {
      Run run{};
      run.gains = gains.data() + r * need * nv;
      run.inv_phi = inv_phi.data() + r * nv;
      run.q0 = q0.data() + r * nv;
      run.v0 = v0.data() + r * nv;
      run.limit = optional(limit, r * nv);
      run.viscous = optional(viscous, r * nv);
      run.coulomb = optional(coulomb, r * nv);
      run.dist = parts == 0 ? nullptr : dist.data() + r * parts * 4 * nv;
      run.dist_kind = parts == 0 ? nullptr : dist_kind.data() + r * parts;
      run.ref = ref_index.data()[r];
      run.plant = plant_index.data()[r];
      run.index = static_cast<int64_t>(r);
      RunLoop loop(p, control, plants[run.plant], run);
      loop.run();
    }
  };
  const size_t workers = std::max<size_t>(1, std::min<size_t>(threads < 1 ? 1 : threads, B));
  if (workers == 1) {
    work(0, 1);
  } else {
    std::vector<std::thread> pool;
    for (size_t w = 1; w < workers; ++w) pool.emplace_back(work, w, workers);
    work(0, workers);
    for (auto& th : pool) th.join();
  }
}

// The compiled floor: `steps` control steps of rnea + `abas` aba (no law, no logs).
double floor_seconds(const std::string& model_text, In q, In v, int steps, int abas) {
  const Model model = load_model(model_text);
  Data data(model);
  Vec qv = Eigen::Map<const Vec>(q.data(), model.nq);
  Vec vv = Eigen::Map<const Vec>(v.data(), model.nv);
  Vec a = Vec::Zero(model.nv), tau(model.nv), acc(model.nv);
  double sink = 0.0;
  nb::gil_scoped_release release;
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    const CRef qc(qv), vc(vv), ac(a);
    tau = pinocchio::rnea(model, data, qc, vc, ac);
    for (int j = 0; j < abas; ++j) {
      const CRef tc(tau);
      acc = pinocchio::aba(model, data, qc, vc, tc, pinocchio::Convention::WORLD);
      sink += acc[0];
    }
    a[0] = 1e-300 * sink;  // keep the calls from being hoisted
  }
  const auto stop = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(stop - start).count();
}

}  // namespace

NB_MODULE(_native, m) {
  m.doc() = "The closed loop of toolkit.sim.loop, compiled against Pinocchio's C++ API.";
  m.attr("PIN_VERSION") = SMC_PIN_VERSION;
  m.attr("PINOCCHIO_VERSION") = PINOCCHIO_VERSION;
  m.def("closed_loop", &closed_loop);
  smc::bind_cycle_law(m);
  m.def("floor_seconds", &floor_seconds,
        "Seconds for `steps` control steps of rnea + `abas` aba, compiled.");
  bind_reference(m);
}
