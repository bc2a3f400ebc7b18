// The control laws of toolkit/control, once, for every compiled caller.
//
// The closed loop (loop.cpp's RunLoop) and the per-cycle law of the real-time
// runner (loop.cpp's NativeLaw) both evaluate a law through LawCore: the
// commanded acceleration a* and the sliding variable s (and PPSMC's bound)
// from the error (e, de), the torque rnea(q, v, a*) on the law's model, the
// law's state (STA's w, ASMC's K, ISMC's z: one field) and the disturbance
// observer's z, created at the first sample and moved over each hold.
//
// The Python laws are the specification: every expression below is theirs,
// in the same order of floating-point operations (no -ffast-math, no FMA
// contraction), so a compiled law gives their numbers up to the last bits of
// the transcendental functions (numpy's SIMD exp, pow, arctanh, tanh against
// the C library's).

#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

namespace smc {

using Model = pinocchio::Model;
using Data = pinocchio::Data;
using Vec = Eigen::VectorXd;
using CRef = Eigen::Ref<const Vec>;

// Law and switching identifiers (toolkit/native/__init__.py uses the same).
enum Law : int {
  SMC = 0, FTSMC = 1, PPSMC = 2, CT = 3, NTSMC = 4, RPPSMC = 5,
  STA = 6, ASMC = 7, ISMC = 8  // the laws with a state (one field, (nv,))
};
enum Switching : int { SIGN = 0, SAT = 1, TANH = 2 };

// Gains per joint of each law, in Law order (toolkit/sim/native.py's GAINS).
constexpr int kGainCounts[] = {3, 5, 7, 2, 3, 8, 3, 6, 3};

// np.sign: -1, 0, 1, NaN for NaN.
inline double sign(double x) {
  if (x > 0.0) return 1.0;
  if (x < 0.0) return -1.0;
  return x;  // 0.0, -0.0 (numpy gives 0.0 for both) or NaN
}

inline double np_sign(double x) {
  double s = sign(x);
  return s == 0.0 ? 0.0 : s;
}

// np.maximum (NaN propagates).
inline double np_maximum(double x, double y) {
  if (std::isnan(x) || std::isnan(y)) return std::isnan(x) ? x : y;
  return x >= y ? x : y;
}

// np.minimum (NaN propagates).
inline double np_minimum(double x, double y) {
  if (std::isnan(x) || std::isnan(y)) return std::isnan(x) ? x : y;
  return x <= y ? x : y;
}

// np.clip(x, lo, hi) = minimum(maximum(x, lo), hi).
inline double np_clip(double x, double lo, double hi) {
  return np_minimum(np_maximum(x, lo), hi);
}

// The switching law of the gains applied to s (sliding_surfaces.switching_function).
struct SwitchingLaw {
  int kind;
  const double* inv_phi;  // (nv,)

  double operator()(double s, int i) const {
    switch (kind) {
      case SAT: return np_clip(s * inv_phi[i], -1.0, 1.0);
      case TANH: return std::tanh(s * inv_phi[i]);
      default: return np_sign(s);
    }
  }
};

// What defines one law: pointers into arrays its owner keeps alive.
struct LawParams {
  int law = SMC;
  int switching = SIGN;
  int nv = 0;
  const double* gains = nullptr;     // (P, nv): the law's per-joint gains
  const double* inv_phi = nullptr;   // (nv,)
  double exponent = 0.0;             // FTSMC's p, NTSMC's gamma
  const double* observer = nullptr;  // (nv,): the observer's gain L, or nullptr
};

// One law with its state; the caller fills e and de, then calls
// acceleration (and torque); next_state moves the state over a hold.
class LawCore {
 public:
  LawCore() = default;
  explicit LawCore(const LawParams& p) { bind(p); }

  void bind(const LawParams& p) {
    p_ = p;
    nv_ = p.nv;
    sw_ = SwitchingLaw{p.switching, p.inv_phi};
    e.resize(nv_); de.resize(nv_); a.resize(nv_); s.resize(nv_);
    bound.resize(nv_); gap_.resize(nv_); lost.resize(nv_);
    z.setZero(nv_); zd.setZero(nv_);
  }

  // The law keeps a state field (STA, ASMC, ISMC).
  bool law_state() const { return p_.law >= STA; }
  // The disturbance observer is on.
  bool observed() const { return p_.observer != nullptr; }
  // A state of any kind (the law's or the observer's).
  bool stateful() const { return law_state() || observed(); }
  // The law has prescribed bounds (PPSMC, RobustPPSMC).
  bool bounded() const { return p_.law == PPSMC || p_.law == RPPSMC; }
  // It integrates what the torque achieved (ISMC's z, the observer's z).
  bool uses_shortfall() const { return observed() || p_.law == ISMC; }

  // The state at the first sample (Controller.initial_state), from e, de
  // there: the law's field, and the observer's z = -L de (δ̂ = 0).
  void initial_state() {
    z.setZero(nv_);
    if (p_.law == ASMC) {
      for (int i = 0; i < nv_; ++i) z[i] = p_.gains[3 * nv_ + i];  // K_min
    } else if (p_.law == ISMC) {
      const double* lam = p_.gains;
      for (int i = 0; i < nv_; ++i) z[i] = -(de[i] + lam[i] * e[i]);
    }
    zd.setZero(nv_);
    if (observed())
      for (int i = 0; i < nv_; ++i) zd[i] = -p_.observer[i] * de[i];
  }

  // a*, s (and the bound) at time t on the law's clock from e, de and the
  // desired acceleration; the observer's δ̂ = z + L de subtracted. Returns
  // the joint whose error left its bound (the Python law's BoundViolation),
  // else -1.
  int acceleration(double t, const double* ad) {
    int bad = -1;
    switch (p_.law) {
      case SMC: smc(ad); break;
      case FTSMC: ftsmc(ad); break;
      case CT: computed_torque(ad); break;
      case NTSMC: ntsmc(ad); break;
      case STA: sta(ad); break;
      case ASMC: asmc(ad); break;
      case ISMC: ismc(ad); break;
      default:  // PPSMC, RPPSMC
        bad = ppsmc(t, ad);
        if (bad < 0 && p_.law == RPPSMC) robust(p_.gains + 7 * nv_);
        break;
    }
    if (bad < 0 && observed())  // the law's acceleration minus δ̂ = z + L ė
      for (int i = 0; i < nv_; ++i) a[i] = a[i] - (zd[i] + p_.observer[i] * de[i]);
    return bad;
  }

  // τ = rnea(q, v, a*) on the law's model; a reference to data.tau.
  const Vec& torque(const Model& model, Data& data, const CRef& q, const CRef& v) const {
    const CRef ac(a);
    return pinocchio::rnea(model, data, q, v, ac);
  }

  // Held.shortfall: aba(q, v, τ_applied) - a* on the law's model, into lost.
  void shortfall(const Model& model, Data& data, const CRef& q, const CRef& v,
                 const CRef& applied) {
    lost = pinocchio::aba(model, data, q, v, applied, pinocchio::Convention::WORLD);
    for (int i = 0; i < nv_; ++i) lost[i] = lost[i] - a[i];
  }

  // Controller.next_state over one hold of dt from the last sample's inputs
  // (e, de, s, a and the desired acceleration ad there); with_lost: a limit
  // clipped the torque and `lost` holds the shortfall Δ.
  void next_state(double dt, const double* ad, bool with_lost) {
    if (observed()) {  // z - Ts L (a - q̈_d + δ̂), a = a* (+ Δ), state at t_k
      const double* ob = p_.observer;
      for (int i = 0; i < nv_; ++i) {
        const double d_hat = zd[i] + ob[i] * de[i];
        const double achieved = with_lost ? a[i] + lost[i] : a[i];
        zd[i] = zd[i] - dt * ob[i] * (achieved - ad[i] + d_hat);
      }
    }
    switch (p_.law) {
      case STA: {  // w - Ts k2 sign(s)
        const double* k2 = p_.gains + 2 * nv_;
        for (int i = 0; i < nv_; ++i) z[i] = z[i] - dt * k2[i] * np_sign(s[i]);
        break;
      }
      case ASMC: {  // clip(K + Ts k̄ |s| sign(|s| - ε), K_min, K_max)
        const double* rate = p_.gains + 2 * nv_;
        const double* k_min = p_.gains + 3 * nv_;
        const double* k_max = p_.gains + 4 * nv_;
        const double* eps = p_.gains + 5 * nv_;
        for (int i = 0; i < nv_; ++i) {
          const double size = std::fabs(s[i]);
          const double gain = z[i] + dt * rate[i] * size * np_sign(size - eps[i]);
          z[i] = np_clip(gain, k_min[i], k_max[i]);
        }
        break;
      }
      case ISMC: {  // z + Ts (k1 σ - Δ) with σ = s - z (back-calculation)
        const double* k1 = p_.gains + nv_;
        for (int i = 0; i < nv_; ++i) {
          const double sigma = s[i] - z[i];
          const double rate = with_lost ? k1[i] * sigma - lost[i] : k1[i] * sigma;
          z[i] = z[i] + dt * rate;
        }
        break;
      }
      default: break;
    }
  }

  // Inputs (e, de), outputs (a, s, bound), the state (z: the law's field;
  // zd: the observer's z) and the last shortfall.
  Vec e, de, a, s, bound, z, zd, lost;

 private:
  // SMC (toolkit/control/smc.py): s = de + λe; a = a_d - λde - k1 s - k2 sw(s).
  void smc(const double* ad) {
    const double* lam = p_.gains;
    const double* k1 = p_.gains + nv_;
    const double* k2 = p_.gains + 2 * nv_;
    for (int i = 0; i < nv_; ++i) {
      const double si = de[i] + lam[i] * e[i];
      s[i] = si;
      a[i] = ad[i] - lam[i] * de[i] - k1[i] * si - k2[i] * sw_(si, i);
    }
  }

  // FTSMC (toolkit/control/ftsmc.py), its fused form.
  void ftsmc(const double* ad) {
    const double* alpha = p_.gains;
    const double* beta = p_.gains + nv_;
    const double* k3 = p_.gains + 2 * nv_;
    const double* k4 = p_.gains + 3 * nv_;
    const double* guard = p_.gains + 4 * nv_;
    const double p = p_.exponent;
    for (int i = 0; i < nv_; ++i) {
      const double abs_e = std::fabs(e[i]);
      const double si =
          de[i] + alpha[i] * e[i] + beta[i] * std::copysign(std::pow(abs_e, p), e[i]);
      const double beta_p = beta[i] * p;
      const double slope = beta_p * std::pow(np_maximum(abs_e, guard[i]), p - 1.0);
      s[i] = si;
      a[i] = ad[i] - (alpha[i] + slope) * de[i] - k3[i] * si - k4[i] * sw_(si, i);
    }
  }

  // ComputedTorque (toolkit/control/computed_torque.py): a = a_d - kd de - kp e,
  // s = de + (kp/kd) e reported.
  void computed_torque(const double* ad) {
    const double* kp = p_.gains;
    const double* kd = p_.gains + nv_;
    for (int i = 0; i < nv_; ++i) {
      a[i] = ad[i] - kd[i] * de[i] - kp[i] * e[i];
      s[i] = de[i] + (kp[i] / kd[i]) * e[i];
    }
  }

  // NTSMC (toolkit/control/ntsmc.py): s = e + sig(de)^γ / β,
  // a = a_d - (β/γ) sig(de)^(2-γ) - k s - η sw(s).
  void ntsmc(const double* ad) {
    const double* beta = p_.gains;
    const double* k = p_.gains + nv_;
    const double* eta = p_.gains + 2 * nv_;
    const double gamma = p_.exponent;
    for (int i = 0; i < nv_; ++i) {
      const double d = de[i];
      const double si = e[i] + (1.0 / beta[i]) * (np_sign(d) * std::pow(std::fabs(d), gamma));
      const double odd = np_sign(d) * std::pow(std::fabs(d), 2.0 - gamma);
      s[i] = si;
      a[i] = ad[i] - (beta[i] / gamma) * odd - k[i] * si - eta[i] * sw_(si, i);
    }
  }

  // STA (toolkit/control/sta.py): a = a_d - λde - k1 |s|^½ sign(s) + w.
  void sta(const double* ad) {
    const double* lam = p_.gains;
    const double* k1 = p_.gains + nv_;
    for (int i = 0; i < nv_; ++i) {
      const double si = de[i] + lam[i] * e[i];
      const double twist = -k1[i] * std::sqrt(std::fabs(si)) * np_sign(si) + z[i];
      s[i] = si;
      a[i] = ad[i] - lam[i] * de[i] + twist;
    }
  }

  // ASMC (toolkit/control/asmc.py): a = a_d - λde - k1 s - K sw(s).
  void asmc(const double* ad) {
    const double* lam = p_.gains;
    const double* k1 = p_.gains + nv_;
    for (int i = 0; i < nv_; ++i) {
      const double si = de[i] + lam[i] * e[i];
      s[i] = si;
      a[i] = ad[i] - lam[i] * de[i] - k1[i] * si - z[i] * sw_(si, i);
    }
  }

  // ISMC (toolkit/control/ismc.py): σ = de + λe, s = σ + z,
  // a = a_d - λde - k1 σ - k2 sw(s).
  void ismc(const double* ad) {
    const double* lam = p_.gains;
    const double* k1 = p_.gains + nv_;
    const double* k2 = p_.gains + 2 * nv_;
    for (int i = 0; i < nv_; ++i) {
      const double sigma = de[i] + lam[i] * e[i];
      const double si = sigma + z[i];
      s[i] = si;
      a[i] = ad[i] - lam[i] * de[i] - k1[i] * sigma - k2[i] * sw_(si, i);
    }
  }

  // RobustPPSMC (toolkit/control/robust_ppsmc.py): the PPSMC law minus η sw(s).
  void robust(const double* eta) {
    for (int i = 0; i < nv_; ++i) a[i] = a[i] - eta[i] * sw_(s[i], i);
  }

  // PPSMC (toolkit/control/ppsmc.py and prescribed_performance.envelope_terms).
  // Returns the joint whose error left its bound (the serial law's
  // BoundViolation), else -1.
  int ppsmc(double t, const double* ad) {
    const double* psi0 = p_.gains;
    const double* psi_inf = p_.gains + nv_;
    const double* delta = p_.gains + 2 * nv_;
    const double* mu = p_.gains + 3 * nv_;
    const double* c = p_.gains + 4 * nv_;
    const double* k5 = p_.gains + 5 * nv_;
    const double* k6 = p_.gains + 6 * nv_;
    bool inside = true;
    for (int i = 0; i < nv_; ++i) {
      const double decay = (psi0[i] - psi_inf[i]) * std::exp(-mu[i] * t);
      const double psi = decay + psi_inf[i];
      const double dpsi = -mu[i] * decay;
      const double ddpsi = mu[i] * mu[i] * decay;
      const double inv_psi = 1.0 / psi;
      const double rate = dpsi * inv_psi;
      bound[i] = delta[i] * psi;
      const double psi_over_delta = psi / delta[i];
      const double curvature = ddpsi * inv_psi - 2.0 * rate * rate;
      const double two_rate = 2.0 * rate;
      const double two_inv_psi = 2.0 * inv_psi;
      const double nu = e[i] * inv_psi;
      const double gap = delta[i] * delta[i] - nu * nu;
      gap_[i] = gap;
      inside = inside && gap > 0.0;
      const double th1 = de[i] - e[i] * rate;
      const double inv_r = psi_over_delta * gap;
      const double si = th1 / inv_r + c[i] * std::atanh(nu * (1.0 / delta[i]));
      const double reach = k5[i] * si + k6[i] * sw_(si, i);
      s[i] = si;
      a[i] = ad[i] + e[i] * curvature + two_rate * de[i] -
             th1 * (nu * th1 * two_inv_psi / gap + c[i]) - reach * inv_r;
    }
    if (inside) return -1;
    // np.argmin(np.where(np.isnan(gap), -inf, gap)): the first NaN, else the least.
    int worst = 0;
    double least = std::numeric_limits<double>::infinity();
    for (int i = 0; i < nv_; ++i) {
      const double g = std::isnan(gap_[i]) ? -std::numeric_limits<double>::infinity() : gap_[i];
      if (g < least) { least = g; worst = i; }
    }
    return worst;
  }

  LawParams p_;
  int nv_ = 0;
  SwitchingLaw sw_{SIGN, nullptr};
  Vec gap_;
};

}  // namespace smc
