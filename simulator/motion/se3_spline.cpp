#include "simulator/motion/se3_spline.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace esvio::sim {

using core::Mat3;
using core::Pose;
using core::Vec3;

namespace {

// Uniform cubic B-spline basis on s in [0, 1] (value, d/ds, d2/ds2).
//   B0 = (1-s)^3/6, B1 = (3s^3 - 6s^2 + 4)/6, B2 = (-3s^3 + 3s^2 + 3s + 1)/6, B3 = s^3/6.
// Cumulative basis lambda_j = sum_{k >= j} B_k (lambda_0 = 1):
//   lambda_1 = (5 + 3s - 3s^2 + s^3)/6, lambda_2 = (1 + 3s + 3s^2 - 2s^3)/6, lambda_3 = s^3/6.
struct Basis {
  std::array<double, 4> B, dB, ddB;  // non-cumulative (position)
  std::array<double, 4> L, dL, ddL;  // cumulative (rotation), index 0 unused (= 1, 0, 0)
};

Basis basis(double s) {
  Basis b;
  const double s2 = s * s, s3 = s2 * s, m = 1.0 - s;
  b.B = {m * m * m / 6.0, (3.0 * s3 - 6.0 * s2 + 4.0) / 6.0,
         (-3.0 * s3 + 3.0 * s2 + 3.0 * s + 1.0) / 6.0, s3 / 6.0};
  b.dB = {-0.5 * m * m, (9.0 * s2 - 12.0 * s) / 6.0, (-9.0 * s2 + 6.0 * s + 3.0) / 6.0, 0.5 * s2};
  b.ddB = {m, 3.0 * s - 2.0, -3.0 * s + 1.0, s};
  b.L = {1.0, (5.0 + 3.0 * s - 3.0 * s2 + s3) / 6.0, (1.0 + 3.0 * s + 3.0 * s2 - 2.0 * s3) / 6.0,
         s3 / 6.0};
  b.dL = {0.0, 0.5 * m * m, (3.0 + 6.0 * s - 6.0 * s2) / 6.0, 0.5 * s2};
  b.ddL = {0.0, s - 1.0, 1.0 - 2.0 * s, s};
  return b;
}

bool finite(const Vec3& v) { return v.allFinite(); }

}  // namespace

Se3Spline Se3Spline::fromControlPoses(double t_start, double dt_knot,
                                      const std::vector<Pose>& poses) {
  if (!std::isfinite(t_start)) throw std::invalid_argument("Se3Spline: t_start is not finite");
  if (!std::isfinite(dt_knot) || dt_knot <= 0.0)
    throw std::invalid_argument("Se3Spline: dt_knot must be finite and > 0");
  if (poses.size() < 4)
    throw std::invalid_argument("Se3Spline: need >= 4 control poses, got " +
                                std::to_string(poses.size()));
  Se3Spline s;
  s.t0_ = t_start;
  s.dt_ = dt_knot;
  s.R_.reserve(poses.size());
  s.p_.reserve(poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const double n = poses[k].q.norm();
    if (!finite(poses[k].p) || !poses[k].q.coeffs().allFinite() || std::abs(n - 1.0) > 1e-6)
      throw std::invalid_argument("Se3Spline: poses[" + std::to_string(k) +
                                  "]: non-finite position or non-unit quaternion");
    s.R_.push_back(poses[k].q.normalized().toRotationMatrix());
    s.p_.push_back(poses[k].p);
  }
  s.precompute();
  return s;
}

void Se3Spline::precompute() {
  d_.assign(R_.size(), Vec3::Zero());
  for (std::size_t k = 1; k < R_.size(); ++k) d_[k] = core::logSO3(R_[k - 1].transpose() * R_[k]);
}

std::vector<Pose> Se3Spline::controlPoses() const {
  std::vector<Pose> out;
  out.reserve(R_.size());
  for (std::size_t k = 0; k < R_.size(); ++k) out.emplace_back(R_[k], p_[k]);
  return out;
}

std::size_t Se3Spline::locate(double t, double* s) const {
  if (empty()) throw std::logic_error("Se3Spline: evaluating an empty spline");
  const double slack = 1e-9 * dt_;
  if (!(t >= t0() - slack && t <= t1() + slack))
    throw std::out_of_range("Se3Spline: t = " + std::to_string(t) + " outside [" +
                            std::to_string(t0()) + ", " + std::to_string(t1()) + "]");
  const double u = std::clamp((t - t0_) / dt_, 0.0, static_cast<double>(numSegments()));
  std::size_t i = static_cast<std::size_t>(std::floor(u));
  if (i >= numSegments()) i = numSegments() - 1;
  *s = std::clamp(u - static_cast<double>(i), 0.0, 1.0);
  return i;
}

Kinematics Se3Spline::evaluate(double t) const {
  double s = 0.0;
  const std::size_t i = locate(t, &s);
  const Basis b = basis(s);
  const double inv_dt = 1.0 / dt_;
  Kinematics k;

  Vec3 p = Vec3::Zero(), v = Vec3::Zero(), a = Vec3::Zero();
  for (int j = 0; j < 4; ++j) {
    p += b.B[j] * p_[i + j];
    v += b.dB[j] * p_[i + j];
    a += b.ddB[j] * p_[i + j];
  }
  k.v_IinG = v * inv_dt;
  k.a_IinG = a * (inv_dt * inv_dt);

  // Sommer et al. recursion with A_j = Exp(lambda_j d_j), R_j = R_{j-1} A_j:
  //   w_j     = A_j^T w_{j-1} + lambda_j' d_j
  //   wdot_j  = A_j^T wdot_{j-1} + lambda_j'' d_j + w_j x (lambda_j' d_j)
  // (differentiate R_j^T dR_j/dt = A_j^T [w_{j-1}]x A_j + [lambda_j' d_j]x once more).
  Mat3 R = R_[i];
  Vec3 w = Vec3::Zero(), wdot = Vec3::Zero();
  for (int j = 1; j <= 3; ++j) {
    const Vec3& d = d_[i + j];
    const Mat3 A = core::expSO3(b.L[j] * d);
    R = R * A;
    const Vec3 wd = (b.dL[j] * inv_dt) * d;
    w = A.transpose() * w + wd;
    wdot = A.transpose() * wdot + (b.ddL[j] * inv_dt * inv_dt) * d + w.cross(wd);
  }
  k.T_ItoG = Pose(R, p);
  k.w_IinI = w;
  k.alpha_IinI = wdot;
  return k;
}

Pose Se3Spline::pose(double t) const { return evaluate(t).T_ItoG; }

Vec3 Se3Spline::position(double t) const {
  double s = 0.0;
  const std::size_t i = locate(t, &s);
  const Basis b = basis(s);
  Vec3 p = Vec3::Zero();
  for (int j = 0; j < 4; ++j) p += b.B[j] * p_[i + j];
  return p;
}

Vec3 Se3Spline::velocity(double t) const { return evaluate(t).v_IinG; }
Vec3 Se3Spline::acceleration(double t) const { return evaluate(t).a_IinG; }
Vec3 Se3Spline::angularVelocity(double t) const { return evaluate(t).w_IinI; }
Vec3 Se3Spline::angularAcceleration(double t) const { return evaluate(t).alpha_IinI; }

Se3Spline Se3Spline::transformed(const Pose& T_GtoW, double time_shift) const {
  if (!std::isfinite(time_shift))
    throw std::invalid_argument("Se3Spline::transformed: time_shift is not finite");
  Se3Spline out = *this;
  out.t0_ = t0_ + time_shift;
  const Mat3 R_GtoW = T_GtoW.R();
  // Partition of unity makes p(t) affine-invariant; d_k = Log((R R_{k-1})^T R R_k) is unchanged,
  // hence R'(t) = R_GtoW R(t) exactly and the body rates are identical.
  for (std::size_t k = 0; k < R_.size(); ++k) {
    out.R_[k] = core::orthonormalize(R_GtoW * R_[k]);
    out.p_[k] = R_GtoW * p_[k] + T_GtoW.p;
  }
  out.precompute();
  return out;
}

core::Trajectory Se3Spline::sample(double rate) const {
  if (!std::isfinite(rate) || rate <= 0.0)
    throw std::invalid_argument("Se3Spline::sample: rate must be > 0");
  core::Trajectory out;
  if (empty()) return out;
  const std::size_t n = static_cast<std::size_t>(std::floor((t1() - t0()) * rate + 1e-9)) + 1;
  out.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = std::min(t0_ + static_cast<double>(k) / rate, t1());
    out.push_back({t, pose(t)});
  }
  return out;
}

// ----------------------------------------------------------------------------------------------
// Fitting.
// ----------------------------------------------------------------------------------------------
namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Triplet = Eigen::Triplet<double>;

struct SampleRef {
  std::size_t seg;
  double s;
};

// Rotation of a segment with control rotations Rc[i..i+3] and the 3x3 Jacobian blocks of
// r = Log(Rmeas^T R(t)) with respect to right perturbations of Rc[i+m], m = 0..3.
// With A_j = Exp(lambda_j d_j), P_j = A_{j+1} ... A_3 (P_3 = I) and R = R_i A_1 A_2 A_3:
//   dR (right, eps) = P_0^T delta_i + sum_j P_j^T Jr(lambda_j d_j) lambda_j dd_j,
//   dd_j = Jr^{-1}(d_j) delta_{i+j} - Jl^{-1}(d_j) delta_{i+j-1}   (d_j = Log(R_{i+j-1}^T R_{i+j})),
// and dr/deps = Jr^{-1}(r).
void rotationResidual(const std::vector<Mat3>& Rc, const std::vector<Vec3>& d, std::size_t i,
                      const Basis& b, const Mat3& Rmeas, Vec3* r, std::array<Mat3, 4>* J) {
  std::array<Mat3, 4> A;
  A[0] = Mat3::Identity();
  for (int j = 1; j <= 3; ++j) A[j] = core::expSO3(b.L[j] * d[i + j]);
  std::array<Mat3, 4> P;  // P[j] = A_{j+1} ... A_3
  P[3] = Mat3::Identity();
  for (int j = 2; j >= 0; --j) P[j] = A[j + 1] * P[j + 1];
  const Mat3 R = Rc[i] * P[0];
  *r = core::logSO3(Rmeas.transpose() * R);
  if (!J) return;
  const Mat3 Jr_inv_r = core::rightJacobianInvSO3(*r);
  for (auto& m : *J) m.setZero();
  (*J)[0] = P[0].transpose();
  for (int j = 1; j <= 3; ++j) {
    const Vec3& dj = d[i + j];
    const Mat3 G = P[j].transpose() * core::rightJacobianSO3(b.L[j] * dj) * b.L[j];
    (*J)[j] += G * core::rightJacobianInvSO3(dj);
    (*J)[j - 1] -= G * core::rightJacobianInvSO3(-dj);  // Jl^{-1}(d) = Jr^{-1}(-d)
  }
  for (auto& m : *J) m = Jr_inv_r * m;
}

}  // namespace

Se3Spline Se3Spline::fit(const core::Trajectory& samples, double dt_knot, double smoothing,
                         SplineFitReport* report) {
  if (!std::isfinite(dt_knot) || dt_knot <= 0.0)
    throw std::invalid_argument("Se3Spline::fit: dt_knot must be finite and > 0");
  if (!std::isfinite(smoothing) || smoothing < 0.0)
    throw std::invalid_argument("Se3Spline::fit: smoothing must be finite and >= 0");
  if (samples.size() < 2)
    throw std::invalid_argument("Se3Spline::fit: need >= 2 samples, got " +
                                std::to_string(samples.size()));
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& sp = samples[k];
    const std::string where = "Se3Spline::fit: samples[" + std::to_string(k) + "]";
    if (!std::isfinite(sp.t)) throw std::invalid_argument(where + ".t: not finite");
    if (k > 0 && !(sp.t > samples[k - 1].t))
      throw std::invalid_argument(where + ".t: not strictly increasing");
    if (!finite(sp.T.p)) throw std::invalid_argument(where + ".p: not finite");
    if (!sp.T.q.coeffs().allFinite() || sp.T.q.norm() < 0.5)
      throw std::invalid_argument(where + ".q: not a rotation");
  }

  const double t_begin = samples.front().t, t_end = samples.back().t;
  const double span = t_end - t_begin;
  const std::size_t nseg =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(span / dt_knot - 1e-6)));
  const double dt = span / static_cast<double>(nseg);
  const std::size_t N = nseg + 3;
  const std::size_t K = samples.size();

  Se3Spline out;
  out.t0_ = t_begin;
  out.dt_ = dt;
  out.p_.assign(N, Vec3::Zero());
  out.R_.assign(N, Mat3::Identity());

  std::vector<SampleRef> ref(K);
  std::vector<Basis> bases(K);
  std::vector<Mat3> Rmeas(K);
  for (std::size_t k = 0; k < K; ++k) {
    const double u = std::clamp((samples[k].t - t_begin) / dt, 0.0, static_cast<double>(nseg));
    std::size_t i = static_cast<std::size_t>(std::floor(u));
    if (i >= nseg) i = nseg - 1;
    ref[k] = {i, std::clamp(u - static_cast<double>(i), 0.0, 1.0)};
    bases[k] = basis(ref[k].s);
    Rmeas[k] = samples[k].T.q.normalized().toRotationMatrix();
  }
  // Mean-normalised weights (see header): data weight 1 per sample, smoothing weight per
  // second-difference row = smoothing * K / (#rows).
  const std::size_t n_smooth = N >= 3 ? N - 2 : 0;
  const double w_s = n_smooth > 0 ? smoothing * static_cast<double>(K) / n_smooth : 0.0;

  // ---- positions: (A^T A + w_s D^T D) c = A^T p, three right-hand sides ----
  {
    std::vector<Triplet> trip;
    trip.reserve(K * 16 + n_smooth * 9);
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(N), 3);
    for (std::size_t k = 0; k < K; ++k) {
      const std::size_t i = ref[k].seg;
      for (int a = 0; a < 4; ++a) {
        rhs.row(static_cast<Eigen::Index>(i + a)) += bases[k].B[a] * samples[k].T.p.transpose();
        for (int c = 0; c < 4; ++c)
          trip.emplace_back(static_cast<int>(i + a), static_cast<int>(i + c),
                            bases[k].B[a] * bases[k].B[c]);
      }
    }
    const std::array<double, 3> dd = {1.0, -2.0, 1.0};
    for (std::size_t m = 0; m < n_smooth && w_s > 0.0; ++m)
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c)
          trip.emplace_back(static_cast<int>(m + a), static_cast<int>(m + c), w_s * dd[a] * dd[c]);
    SpMat H(static_cast<Eigen::Index>(N), static_cast<Eigen::Index>(N));
    H.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<SpMat> ldlt(H);
    if (ldlt.info() != Eigen::Success)
      throw std::invalid_argument(
          "Se3Spline::fit: positions under-determined (a knot interval has no samples); "
          "increase dt_knot or smoothing");
    const Eigen::MatrixXd c = ldlt.solve(rhs);
    for (std::size_t n = 0; n < N; ++n) out.p_[n] = c.row(static_cast<Eigen::Index>(n)).transpose();
    if (!c.allFinite() || ldlt.vectorD().minCoeff() <= 1e-14 * ldlt.vectorD().maxCoeff())
      throw std::invalid_argument(
          "Se3Spline::fit: positions under-determined (a knot interval has no samples); "
          "increase dt_knot or smoothing");
  }

  // ---- rotations: Levenberg-Marquardt on SO(3) ----
  for (std::size_t n = 0; n < N; ++n) {
    // Control point n is centred at t_begin + (n - 1) dt.
    const double tc = std::clamp(t_begin + (static_cast<double>(n) - 1.0) * dt, t_begin, t_end);
    Pose T;
    core::interpolateAt(samples, tc, &T);
    out.R_[n] = T.R();
  }
  out.precompute();

  auto cost = [&](const Se3Spline& sp) {
    double c = 0.0;
    for (std::size_t k = 0; k < K; ++k) {
      Vec3 r;
      rotationResidual(sp.R_, sp.d_, ref[k].seg, bases[k], Rmeas[k], &r, nullptr);
      c += r.squaredNorm();
    }
    for (std::size_t m = 1; m + 1 < N && w_s > 0.0; ++m)
      c += w_s * (sp.d_[m + 1] - sp.d_[m]).squaredNorm();
    return c;
  };

  const Eigen::Index dim = static_cast<Eigen::Index>(3 * N);
  double current = cost(out);
  double mu = 1e-6;
  int iters = 0;
  bool converged = false;
  constexpr int kMaxIterations = 50;
  for (; iters < kMaxIterations && !converged; ++iters) {
    std::vector<Triplet> trip;
    trip.reserve(K * 144 + N * 27);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
    std::array<Mat3, 4> J;
    auto addBlock = [&](std::size_t a, std::size_t c, const Mat3& M) {
      for (int u = 0; u < 3; ++u)
        for (int v = 0; v < 3; ++v)
          trip.emplace_back(static_cast<int>(3 * a + u), static_cast<int>(3 * c + v), M(u, v));
    };
    for (std::size_t k = 0; k < K; ++k) {
      Vec3 r;
      const std::size_t i = ref[k].seg;
      rotationResidual(out.R_, out.d_, i, bases[k], Rmeas[k], &r, &J);
      for (int a = 0; a < 4; ++a) {
        g.segment<3>(static_cast<Eigen::Index>(3 * (i + a))) += J[a].transpose() * r;
        for (int c = 0; c < 4; ++c) addBlock(i + a, i + c, J[a].transpose() * J[c]);
      }
    }
    if (w_s > 0.0) {
      // e_m = d_{m+1} - d_m;  d_n depends on R_{n-1} (-Jl^{-1}(d_n)) and R_n (Jr^{-1}(d_n)).
      for (std::size_t m = 1; m + 1 < N; ++m) {
        const Vec3 e = out.d_[m + 1] - out.d_[m];
        const std::array<std::size_t, 3> idx = {m - 1, m, m + 1};
        std::array<Mat3, 3> Je;
        Je[0] = core::rightJacobianInvSO3(-out.d_[m]);
        Je[1] = -core::rightJacobianInvSO3(-out.d_[m + 1]) - core::rightJacobianInvSO3(out.d_[m]);
        Je[2] = core::rightJacobianInvSO3(out.d_[m + 1]);
        for (int a = 0; a < 3; ++a) {
          g.segment<3>(static_cast<Eigen::Index>(3 * idx[a])) += w_s * Je[a].transpose() * e;
          for (int c = 0; c < 3; ++c) addBlock(idx[a], idx[c], w_s * Je[a].transpose() * Je[c]);
        }
      }
    }
    SpMat H(dim, dim);
    H.setFromTriplets(trip.begin(), trip.end());
    const Eigen::VectorXd diag = H.diagonal();
    const double diag_max = std::max(diag.maxCoeff(), 1e-300);

    bool accepted = false;
    for (int attempt = 0; attempt < 10 && !accepted; ++attempt) {
      SpMat Hd = H;
      for (Eigen::Index n = 0; n < dim; ++n) Hd.coeffRef(n, n) += mu * (diag(n) + 1e-9 * diag_max);
      Eigen::SimplicialLDLT<SpMat> ldlt(Hd);
      if (ldlt.info() != Eigen::Success) {
        mu *= 10.0;
        continue;
      }
      const Eigen::VectorXd step = -ldlt.solve(g);
      Se3Spline trial = out;
      for (std::size_t n = 0; n < N; ++n)
        trial.R_[n] = out.R_[n] * core::expSO3(step.segment<3>(static_cast<Eigen::Index>(3 * n)));
      trial.precompute();
      const double c_new = cost(trial);
      if (c_new <= current) {
        const double rel = (current - c_new) / std::max(current, 1e-300);
        out = std::move(trial);
        accepted = true;
        mu = std::max(mu * 0.1, 1e-12);
        if (step.lpNorm<Eigen::Infinity>() < 1e-11 || rel < 1e-12 || c_new < 1e-24)
          converged = true;
        current = c_new;
      } else {
        mu *= 10.0;
      }
    }
    if (!accepted) {
      converged = true;  // no descent possible at machine precision: at the minimum
    }
  }
  for (auto& R : out.R_) R = core::orthonormalize(R);
  out.precompute();

  if (report) {
    SplineFitReport& rep = *report;
    rep = SplineFitReport{};
    rep.num_samples = K;
    rep.num_control_points = N;
    rep.dt_knot = dt;
    rep.rotation_iterations = iters;
    rep.rotation_converged = converged;
    double sp = 0.0, sr = 0.0;
    for (const auto& smp : samples) {
      const Pose T = out.pose(smp.t);
      const double ep = (T.p - smp.T.p).norm();
      const double er = core::logSO3(smp.T.R().transpose() * T.R()).norm();
      sp += ep * ep;
      sr += er * er;
      rep.max_position = std::max(rep.max_position, ep);
      rep.max_rotation = std::max(rep.max_rotation, er);
    }
    rep.rms_position = std::sqrt(sp / static_cast<double>(K));
    rep.rms_rotation = std::sqrt(sr / static_cast<double>(K));
  }
  return out;
}

}  // namespace esvio::sim
