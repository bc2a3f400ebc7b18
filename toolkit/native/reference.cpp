// The joint reference on a time grid of toolkit/task/ik/grid.py, compiled
// against Pinocchio's C++ API.
//
// The Python code (toolkit.task.ik.grid, .field, .solve) is the specification
// and the fallback: every function below is one of its paths, written with its
// expressions in its order (the small SPD solve by Cramer's rule, the damped
// Newton steps capped at 0.5 rad, the RK4 step on the manifold, the central
// difference of the field for q̈). Python samples the path into arrays (at the
// grid's times, and at the RK4 and difference stage times t, t + h/2, t + ε,
// t - ε of a closed-loop field), checks what it checks before the IK (reach,
// plane), and checks the singular values (of the Jacobians the exact paths
// return, or those the fields return) and the joint limits afterwards; a sample whose Newton iteration fails returns its index, and
// Python then runs its own code, which raises the error with its message.
//
// Functions (each takes the model as Model::saveToString text and the frame id):
//   position_exact  exact IK per sample and the Jacobians there       (_track_exact)
//   position_field  the position CLIK field followed with RK4          (_track_redundant)
//   pose_exact      6-D exact IK per sample and the 6-D Jacobians      (_track_pose_exact)
//   pose_field      the pose CLIK field followed with RK4              (_track_pose_redundant)
//   jdot_v          J̇q̇ at N (q, v), for the exact paths' q̈
//   frame_positions a frame's world position at N configurations
//                   (toolkit.robot.model.PinocchioModel.frame_positions)
// The exact paths' q̇ and q̈ stay numpy's (batched pinv and solve, as the
// Python code does them): with q and the Jacobians Pinocchio's own, the exact
// position reference is the Python one bit for bit (its Newton steps from the
// extrapolated start fall below q's last bit; a sliding-mode run chattering
// below its sampled layer turns a last-bit difference into another chattering
// index). The 6-D IK's q agrees to ~1e-15 (Eigen's 6x6 LU, not LAPACK's).

#include "reference.hpp"

#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/serialization/model.hpp>
#include <pinocchio/spatial/explog.hpp>

namespace nb = nanobind;

namespace {

using Model = pinocchio::Model;
using Data = pinocchio::Data;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat6x = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::c_contig, nb::device::cpu>;

// toolkit.task.ik.field.DIFFERENCE_STEP: the central difference of the field.
constexpr double kEps = 1e-5;

Model load(const std::string& text) {
  Model model;
  model.loadFromString(text);
  return model;
}

void need(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(what);
}

// The calls of toolkit.robot.model.PinocchioModel the IK makes, on one Data.
struct Kinematics {
  const Model& model;
  Data data;
  pinocchio::FrameIndex fid;
  Mat6x jac;
  Vec zero_v;

  Kinematics(const Model& m, int64_t frame)
      : model(m), data(m), fid(static_cast<pinocchio::FrameIndex>(frame)),
        jac(6, m.nv), zero_v(Vec::Zero(m.nv)) {
    need(frame >= 0 && static_cast<size_t>(frame) < m.frames.size(), "no such frame id");
  }

  // frame_position: forwardKinematics, then updateFramePlacement.
  Vec3 position(const Vec& q) {
    pinocchio::forwardKinematics(model, data, q);
    return pinocchio::updateFramePlacement(model, data, fid).translation();
  }

  // frame_jacobian6 (frame_jacobian is its top 3 rows): LOCAL_WORLD_ALIGNED.
  const Mat6x& jacobian(const Vec& q) {
    jac.setZero();
    pinocchio::computeFrameJacobian(model, data, q, fid, pinocchio::LOCAL_WORLD_ALIGNED, jac);
    return jac;
  }

  // frame_placement: world rotation and position.
  const pinocchio::SE3& placement(const Vec& q) {
    pinocchio::forwardKinematics(model, data, q);
    return pinocchio::updateFramePlacement(model, data, fid);
  }

  // frame_jdot_v6: the classical acceleration at a = 0, [linear; angular].
  Vec6 jdot_v(const Vec& q, const Vec& v) {
    pinocchio::forwardKinematics(model, data, q, v, zero_v);
    const auto motion = pinocchio::getFrameClassicalAcceleration(
        model, data, fid, pinocchio::LOCAL_WORLD_ALIGNED);
    Vec6 out;
    out << motion.linear(), motion.angular();
    return out;
  }

  Vec integrate(const Vec& q, const Vec& dq) const {
    Vec out(model.nq);
    pinocchio::integrate(model, q, dq, out);
    return out;
  }

  Vec difference(const Vec& q0, const Vec& q1) const {
    Vec out(model.nv);
    pinocchio::difference(model, q0, q1, out);
    return out;
  }

  // pose_error: [p_d - p(q); log3(R_d R(q)ᵀ)].
  Vec6 pose_error(const Vec& q, const Mat3& rotation, const Vec3& position) {
    const pinocchio::SE3& m = placement(q);
    const Mat3 relative = rotation * m.rotation().transpose();
    Vec6 e;
    e << position - m.translation(), pinocchio::log3(relative);
    return e;
  }
};

// toolkit.task.ik.solve.solve_spd: (g + d I) x = b for n = 1, 2, 3 by Cramer's rule.
Vec solve_spd(const Mat& g, const Vec& b, double damping_sq) {
  const Eigen::Index size = b.size();
  if (size == 3) {
    const double a00 = g(0, 0) + damping_sq, a01 = g(0, 1), a02 = g(0, 2);
    const double a11 = g(1, 1) + damping_sq, a12 = g(1, 2), a22 = g(2, 2) + damping_sq;
    const double b0 = b[0], b1 = b[1], b2 = b[2];
    const double c00 = a11 * a22 - a12 * a12;
    const double c01 = a02 * a12 - a01 * a22;
    const double c02 = a01 * a12 - a02 * a11;
    const double det = a00 * c00 + a01 * c01 + a02 * c02;
    const double c11 = a00 * a22 - a02 * a02;
    const double c12 = a01 * a02 - a00 * a12;
    const double c22 = a00 * a11 - a01 * a01;
    Vec x(3);
    x << (c00 * b0 + c01 * b1 + c02 * b2) / det, (c01 * b0 + c11 * b1 + c12 * b2) / det,
        (c02 * b0 + c12 * b1 + c22 * b2) / det;
    return x;
  }
  if (size == 2) {
    const double g00 = g(0, 0) + damping_sq, g01 = g(0, 1), g11 = g(1, 1) + damping_sq;
    const double b0 = b[0], b1 = b[1];
    const double det = g00 * g11 - g01 * g01;
    Vec x(2);
    x << (g11 * b0 - g01 * b1) / det, (g00 * b1 - g01 * b0) / det;
    return x;
  }
  return b / (g(0, 0) + damping_sq);
}

// The step cap of the Newton iterations: |dq|_inf <= 0.5 rad.
void cap(Vec& dq) {
  const double step = dq.cwiseAbs().maxCoeff();
  if (step > 0.5) dq *= 0.5 / step;
}

// solve_position_ik from q (in place); false when the residual stays above tol.
bool position_ik(Kinematics& kin, const Vec3& target, Vec& q, double tol, int iterations,
                 double damping) {
  const double damping_sq = damping * damping;
  for (int i = 0; i < iterations; ++i) {
    const Vec3 error = target - kin.position(q);
    if (error.dot(error) < tol * tol) return true;
    const Mat jac = kin.jacobian(q).topRows(3);
    Vec dq = jac.transpose() * solve_spd(jac * jac.transpose(), error, damping_sq);
    cap(dq);
    q = kin.integrate(q, dq);
  }
  return false;
}

// solve_pose_ik from q (in place); false when the error stays above tol.
bool pose_ik(Kinematics& kin, const Mat3& rotation, const Vec3& position, Vec& q, double tol,
             int iterations, double damping) {
  const Mat6 eye = damping * damping * Mat6::Identity();
  for (int i = 0; i < iterations; ++i) {
    const Vec6 error = kin.pose_error(q, rotation, position);
    if (error.dot(error) < tol * tol) return true;
    const Mat6x& jac = kin.jacobian(q);
    const Mat6 g = jac * jac.transpose() + eye;
    Vec dq = jac.transpose() * g.partialPivLu().solve(error);
    cap(dq);
    q = kin.integrate(q, dq);
  }
  return false;
}

// solve_samples: the start of sample k, the quadratic extrapolation of the
// three before it (vector-space q) or the previous sample.
void warm_start(const double* q_out, int64_t k, int nq, bool extrapolate, Vec& q) {
  if (k >= 3 && extrapolate) {
    for (int i = 0; i < nq; ++i) {
      const double a = q_out[(k - 1) * nq + i], b = q_out[(k - 2) * nq + i];
      q[i] = 3.0 * (a - b) + q_out[(k - 3) * nq + i];
    }
  }
}

Eigen::Map<const Vec3> vec3(const double* data, int64_t row) {
  return Eigen::Map<const Vec3>(data + 3 * row);
}

void store(double* out, int64_t row, const Vec& x) {
  std::copy(x.data(), x.data() + x.size(), out + row * x.size());
}

// A (r, n) matrix as row `row` of a C-contiguous (N, r, n) array.
void store_rows(const Mat& m, double* out, int64_t row) {
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      out + row * m.size(), m.rows(), m.cols()) = m;
}

void singular_values(const Mat& jac, double* out, int64_t row) {
  const Eigen::JacobiSVD<Mat> svd(jac);
  const Vec& s = svd.singularValues();
  store(out, row, s);
}

// _track_exact's IK: exact IK per sample (tolerance tol), each warm-started
// as solve_samples does, and the linear Jacobians (N, 3, nv) at the solutions
// (Python takes q̇ and q̈ from them with numpy's batched pinv, as its own code
// does, so the exact reference is the Python one bit for bit). Returns -1, or
// the first sample whose IK failed.
int64_t position_exact(const std::string& text, int64_t frame, In p, In q_init, double tol,
                       int iterations, double damping, bool extrapolate, Out q_out,
                       Out jac_out) {
  const Model model = load(text);
  Kinematics kin(model, frame);
  const int nq = model.nq, nv = model.nv;
  const int64_t count = static_cast<int64_t>(p.size() / 3);
  need(p.size() == static_cast<size_t>(3 * count), "p must be (N, 3)");
  need(q_init.size() == static_cast<size_t>(nq), "q_init must be (nq,)");
  need(q_out.size() == static_cast<size_t>(count * nq) &&
           jac_out.size() == static_cast<size_t>(count * 3 * nv),
       "outputs must be (N, nq) and (N, 3, nv)");
  nb::gil_scoped_release release;
  double* qs = q_out.data();
  Vec q = Eigen::Map<const Vec>(q_init.data(), nq);
  for (int64_t k = 0; k < count; ++k) {
    warm_start(qs, k, nq, extrapolate, q);
    if (!position_ik(kin, vec3(p.data(), k), q, tol, iterations, damping)) return k;
    store(qs, k, q);
  }
  for (int64_t k = 0; k < count; ++k) {
    q = Eigen::Map<const Vec>(qs + k * nq, nq);
    store_rows(kin.jacobian(q).topRows(3), jac_out.data(), k);
  }
  return -1;
}

// frame_jdot_v6 at N (q, v): J̇q̇ (N, 6), [linear; angular].
void jdot_v(const std::string& text, int64_t frame, In q, In v, Out out) {
  const Model model = load(text);
  Kinematics kin(model, frame);
  const int nq = model.nq, nv = model.nv;
  const size_t count = q.size() / nq;
  need(q.size() == count * nq && v.size() == count * nv && out.size() == count * 6,
       "q (N, nq), v (N, nv), out (N, 6)");
  nb::gil_scoped_release release;
  for (size_t k = 0; k < count; ++k) {
    const Vec qk = Eigen::Map<const Vec>(q.data() + k * nq, nq);
    const Vec vk = Eigen::Map<const Vec>(v.data() + k * nv, nv);
    store(out.data(), static_cast<int64_t>(k), kin.jdot_v(qk, vk));
  }
}

// PinocchioModel.frame_positions: forwardKinematics, then
// updateFramePlacement, at N configurations q (N, nq); out (N, 3). The same
// calls as its Python loop, so the positions are Pinocchio's bit for bit.
void frame_positions(const std::string& text, int64_t frame, In q, Out out) {
  const Model model = load(text);
  Kinematics kin(model, frame);
  const int nq = model.nq;
  const size_t count = q.size() / nq;
  need(q.size() == count * nq && out.size() == count * 3, "q (N, nq), out (N, 3)");
  nb::gil_scoped_release release;
  Vec qk(nq);
  for (size_t k = 0; k < count; ++k) {
    qk = Eigen::Map<const Vec>(q.data() + k * nq, nq);
    const Vec3 p = kin.position(qk);
    std::copy(p.data(), p.data() + 3, out.data() + 3 * k);
  }
}

// field.follow: (q, q̇, q̈) at N samples h apart of the solution of q̇ = field
// from q0; field(stage, k, q) is the field for sample k's target at stage 0
// (t_k), 1 (t_k + h/2), 2 (t_k + ε) or 3 (t_k - ε).
template <class Field>
void follow(Kinematics& kin, Field field, Vec q, int64_t count, double h, double* q_out,
            double* v_out, double* a_out) {
  const double eps = kEps;
  for (int64_t k = 0; k < count; ++k) {
    const Vec v = field(0, k, q);
    const Vec forward = field(2, k, kin.integrate(q, eps * v));
    const Vec backward = field(3, k, kin.integrate(q, -eps * v));
    const Vec a = (forward - backward) / (2 * eps);
    store(q_out, k, q);
    store(v_out, k, v);
    store(a_out, k, a);
    if (k == count - 1) break;
    const Vec k2 = field(1, k, kin.integrate(q, h / 2 * v));
    const Vec k3 = field(1, k, kin.integrate(q, h / 2 * k2));
    const Vec k4 = field(0, k + 1, kin.integrate(q, h * k3));
    const Vec sum = ((v + 2 * k2) + 2 * k3) + k4;
    q = kin.integrate(q, h / 6 * sum);
  }
}

void check_outputs(size_t count, int nq, int nv, size_t m, const Out& q_out, const Out& v_out,
                   const Out& a_out, const Out& sigma_out) {
  need(q_out.size() == count * nq && v_out.size() == count * nv &&
           a_out.size() == count * nv && sigma_out.size() == count * m,
       "outputs must be (N, nq), (N, nv), (N, nv), (N, m)");
}

// _track_redundant: PositionField (basis (r, 3) rows, or none) followed from
// q0; sigma (N, min(3, nv)) of the linear Jacobian at the samples.
void position_field(const std::string& text, int64_t frame, In stage_p, In stage_v, In q0,
                    In posture, double task_gain, double posture_gain, In basis, double h,
                    Out q_out, Out v_out, Out a_out, Out sigma_out) {
  const Model model = load(text);
  Kinematics kin(model, frame);
  const int nq = model.nq, nv = model.nv;
  const size_t count = stage_p.size() / 12;
  need(stage_p.size() == 12 * count && stage_v.size() == stage_p.size(),
       "stage_p and stage_v must be (4, N, 3)");
  need(q0.size() == static_cast<size_t>(nq) && posture.size() == static_cast<size_t>(nq),
       "q0 and posture must be (nq,)");
  const int64_t rows = static_cast<int64_t>(basis.size() / 3);
  need(basis.size() == static_cast<size_t>(3 * rows) && rows <= 3, "basis must be (r, 3)");
  check_outputs(count, nq, nv, std::min(3, nv), q_out, v_out, a_out, sigma_out);
  nb::gil_scoped_release release;
  const Vec target = Eigen::Map<const Vec>(posture.data(), nq);
  Mat projection;
  if (rows > 0)
    projection = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
        basis.data(), rows, 3);
  const double* ps = stage_p.data();
  const double* vs = stage_v.data();
  auto field = [&](int stage, int64_t k, const Vec& q) -> Vec {
    const Mat6x& j6 = kin.jacobian(q);
    const Vec3 p = kin.data.oMf[kin.fid].translation();  // frame_position's value
    const int64_t row = static_cast<int64_t>(stage * count) + k;
    const Vec3 pd = vec3(ps, row), pdot = vec3(vs, row);
    Mat jac = j6.topRows(3);
    Vec task = pdot + task_gain * (pd - p);
    if (rows > 0) {
      jac = projection * jac;
      task = projection * task;
    }
    const Vec post = posture_gain * kin.difference(q, target);
    const Vec x = solve_spd(jac * jac.transpose(), task - jac * post, 0.0);
    return post + jac.transpose() * x;
  };
  follow(kin, field, Eigen::Map<const Vec>(q0.data(), nq), static_cast<int64_t>(count), h,
         q_out.data(), v_out.data(), a_out.data());
  for (size_t k = 0; k < count; ++k) {
    const Vec q = Eigen::Map<const Vec>(q_out.data() + k * nq, nq);
    singular_values(kin.jacobian(q).topRows(3), sigma_out.data(), static_cast<int64_t>(k));
  }
}

Mat3 rotation_at(const double* data, int64_t row) {
  return Eigen::Map<const RowMat3>(data + 9 * row);
}

// _track_pose_exact's IK: 6-D exact IK per sample (tolerance tol), and the
// 6-D Jacobians (N, 6, nv) at the solutions (Python solves q̇ and q̈ with
// them as its own code does). Returns -1, or the first sample whose IK failed.
int64_t pose_exact(const std::string& text, int64_t frame, In p, In rotation, In q_init,
                   double tol, int iterations, double damping, bool extrapolate, Out q_out,
                   Out jac_out) {
  const Model model = load(text);
  Kinematics kin(model, frame);
  const int nq = model.nq, nv = model.nv;
  const size_t count = p.size() / 3;
  need(p.size() == 3 * count && rotation.size() == 9 * count, "p (N, 3), rotation (N, 3, 3)");
  need(q_init.size() == static_cast<size_t>(nq), "q_init must be (nq,)");
  need(q_out.size() == count * nq && jac_out.size() == count * 6 * nv,
       "outputs must be (N, nq) and (N, 6, nv)");
  nb::gil_scoped_release release;
  double* qs = q_out.data();
  Vec q = Eigen::Map<const Vec>(q_init.data(), nq);
  for (int64_t k = 0; k < static_cast<int64_t>(count); ++k) {
    warm_start(qs, k, nq, extrapolate, q);
    if (!pose_ik(kin, rotation_at(rotation.data(), k), vec3(p.data(), k), q, tol, iterations,
                 damping))
      return k;
    store(qs, k, q);
  }
  for (int64_t k = 0; k < static_cast<int64_t>(count); ++k) {
    q = Eigen::Map<const Vec>(qs + k * nq, nq);
    store_rows(kin.jacobian(q), jac_out.data(), k);
  }
  return -1;
}

// _track_pose_redundant: PoseField followed from q0; the targets at the four
// stages, p, v, omega (4, N, 3) and rotation (4, N, 3, 3); sigma (N, 6).
void pose_field(const std::string& text, int64_t frame, In stage_p, In stage_v,
                In stage_rotation, In stage_omega, In q0, In posture, double task_gain,
                double posture_gain, double h, Out q_out, Out v_out, Out a_out,
                Out sigma_out) {
  const Model model = load(text);
  Kinematics kin(model, frame);
  const int nq = model.nq, nv = model.nv;
  const size_t count = stage_p.size() / 12;
  need(stage_p.size() == 12 * count && stage_v.size() == stage_p.size() &&
           stage_omega.size() == stage_p.size() && stage_rotation.size() == 36 * count,
       "stage p, v, omega (4, N, 3) and rotation (4, N, 3, 3)");
  need(q0.size() == static_cast<size_t>(nq) && posture.size() == static_cast<size_t>(nq),
       "q0 and posture must be (nq,)");
  check_outputs(count, nq, nv, std::min(6, nv), q_out, v_out, a_out, sigma_out);
  nb::gil_scoped_release release;
  const Vec target = Eigen::Map<const Vec>(posture.data(), nq);
  auto field = [&](int stage, int64_t k, const Vec& q) -> Vec {
    const int64_t row = static_cast<int64_t>(stage * count) + k;
    const Mat jac = kin.jacobian(q);
    const Vec6 error =
        kin.pose_error(q, rotation_at(stage_rotation.data(), row), vec3(stage_p.data(), row));
    Vec6 task;
    task << vec3(stage_v.data(), row), vec3(stage_omega.data(), row);
    task = task + task_gain * error;
    const Vec post = posture_gain * kin.difference(q, target);
    const Mat g = jac * jac.transpose();
    return post + jac.transpose() * g.partialPivLu().solve(task - jac * post);
  };
  follow(kin, field, Eigen::Map<const Vec>(q0.data(), nq), static_cast<int64_t>(count), h,
         q_out.data(), v_out.data(), a_out.data());
  for (size_t k = 0; k < count; ++k) {
    const Vec q = Eigen::Map<const Vec>(q_out.data() + k * nq, nq);
    singular_values(kin.jacobian(q), sigma_out.data(), static_cast<int64_t>(k));
  }
}

}  // namespace

void bind_reference(nb::module_& m) {
  m.def("reference_position_exact", &position_exact,
        "Exact position IK per sample and the linear Jacobians (task.ik.grid._track_exact).");
  m.def("reference_position_field", &position_field,
        "The position CLIK field followed with RK4 (task.ik.grid._track_redundant).");
  m.def("reference_pose_exact", &pose_exact,
        "Exact 6-D IK per sample and the 6-D Jacobians (task.ik.grid._track_pose_exact).");
  m.def("reference_jdot_v", &jdot_v, "J̇q̇ (N, 6) of a frame at N (q, v), world axes.");
  m.def("frame_positions", &frame_positions,
        "World positions (N, 3) of a frame at N configurations (robot.model.frame_positions).");
  m.def("reference_pose_field", &pose_field,
        "The pose CLIK field followed with RK4 (task.ik.grid._track_pose_redundant).");
}
