#include "estimator/msckf/dynamic_initializer.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "estimator/msckf/initializer.h"
#include "estimator/msckf/propagator.h"

namespace esvio::msckf {

std::string DynamicInitializerOptions::validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!pos(window)) return "window: must be > 0";
  if (!nonneg(min_span) || min_span > window) return "min_span: must be in [0, window]";
  if (min_frames < 3) return "min_frames: must be >= 3";
  if (max_frames < min_frames) return "max_frames: must be >= min_frames";
  if (min_stereo_features < 3) return "min_stereo_features: must be >= 3";
  if (min_pose_inliers < 3) return "min_pose_inliers: must be >= 3";
  if (!pos(min_depth)) return "min_depth: must be > 0";
  if (!pos(max_depth) || max_depth <= min_depth) return "max_depth: must be > min_depth";
  if (!pos(max_stereo_px)) return "max_stereo_px: must be > 0";
  if (!pos(inlier_px)) return "inlier_px: must be > 0";
  if (!pos(huber_px)) return "huber_px: must be > 0";
  if (ransac_iterations < 0) return "ransac_iterations: must be >= 0";
  if (refine_rounds < 0) return "refine_rounds: must be >= 0";
  if (ba_iterations < 0) return "ba_iterations: must be >= 0";
  if (!nonneg(sigma_gyro_floor)) return "sigma_gyro_floor: must be >= 0";
  if (!nonneg(min_translation)) return "min_translation: must be >= 0";
  if (!nonneg(min_rotation)) return "min_rotation: must be >= 0";
  if (!pos(max_reproj_rms_px)) return "max_reproj_rms_px: must be > 0";
  if (!pos(max_rotation_residual)) return "max_rotation_residual: must be > 0";
  if (!pos(max_gravity_error)) return "max_gravity_error: must be > 0";
  if (!pos(sigma_vision_position)) return "sigma_vision_position: must be > 0";
  if (!nonneg(max_imu_extrapolation)) return "max_imu_extrapolation: must be >= 0";
  if (std::string e = validatePriorStds(sigma_tilt, sigma_yaw, sigma_position, sigma_velocity,
                                        sigma_bg, sigma_ba);
      !e.empty())
    return e;
  return "";
}

namespace {

using core::ImuSample;
using core::Mat23;
using core::Vec2;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct Obs {
  int frame = 0;
  int cam = 0;
  Vec2 uv = Vec2::Zero();
};

struct Track {
  Vec3 X_W = Vec3::Zero();
  bool has_point = false;
  std::vector<Obs> obs;
};

struct FrameData {
  double t_cam = 0.0;
  double t_imu = 0.0;
  std::map<uint64_t, StereoUv> uv;
  std::map<uint64_t, Vec3> stereo;  ///< triangulated point in this frame's left camera
  Pose T_WtoC0;
};

/// One observation of a known point from a frame with pose T_WtoC0 (for point refinement).
struct PointObs {
  const Pose* T_WtoC0;
  int cam;
  Vec2 uv;
};
/// One observation of a known point X_W (for pose refinement).
struct PoseObs {
  Vec3 X_W;
  int cam;
  Vec2 uv;
};

double huberWeight(double e, double k) { return e <= k ? 1.0 : k / e; }

/// Projection geometry of the rig in the left-camera frame.
class StereoGeometry {
 public:
  StereoGeometry(const core::RigCalibration& rig, const DynamicInitializerOptions& o) : opt_(o) {
    T_C0toC_[0] = Pose();
    T_C0toC_[1] = rig.T_C0toC1();
    R_C0toC_[0] = Mat3::Identity();
    R_C0toC_[1] = T_C0toC_[1].R();
    model_[0] = &rig.cam[0].model;
    model_[1] = &rig.cam[1].model;
  }

  /// Pixel residual r = uv - pi(X) of X_C0 (point in the left camera of the observing frame) in
  /// camera `cam`, and d pi / d X_C0. False when the point is not in front of the camera.
  bool residual(const Vec3& X_C0, int cam, const Vec2& uv, Vec2* r, Mat23* H) const {
    const Vec3 X_C = T_C0toC_[cam] * X_C0;
    if (!(X_C.z() > 1e-3)) return false;
    Vec2 uv_hat;
    Mat23 H_p;
    if (!model_[cam]->project(X_C, &uv_hat, &H_p)) return false;
    *r = uv - uv_hat;
    if (H) *H = H_p * R_C0toC_[cam];
    return r->allFinite();
  }

  /// Robust Gauss-Newton on X_W with every observation whose error is within `gate` px.
  /// False (X_W untouched) when the system is singular or the point ends behind a camera.
  bool refinePoint(const std::vector<PointObs>& obs, double gate, int iterations, Vec3* X_W) const {
    Vec3 X = *X_W;
    for (int it = 0; it < iterations; ++it) {
      Mat3 H = Mat3::Zero();
      Vec3 b = Vec3::Zero();
      int used = 0;
      for (const PointObs& o : obs) {
        Vec2 r;
        Mat23 J;
        if (!residual(*o.T_WtoC0 * X, o.cam, o.uv, &r, &J)) continue;
        const double e = r.norm();
        if (e > gate) continue;
        const Mat23 Jw = J * o.T_WtoC0->R();  // d pi / d X_W
        const double w = huberWeight(e, opt_.huber_px);
        H += w * Jw.transpose() * Jw;
        b += w * Jw.transpose() * r;
        ++used;
      }
      if (used < 2) return false;
      Eigen::SelfAdjointEigenSolver<Mat3> es(H);
      if (!(es.eigenvalues()(0) > 1e-9 * es.eigenvalues()(2)) || !(es.eigenvalues()(0) > 0.0))
        return false;
      const Vec3 dx = H.ldlt().solve(b);
      if (!dx.allFinite()) return false;
      X += dx;
      if (dx.norm() < 1e-10 * (1.0 + X.norm())) break;
    }
    for (const PointObs& o : obs) {
      const Vec3 Xc = *o.T_WtoC0 * X;
      if (!(Xc.z() > opt_.min_depth * 0.5)) return false;
    }
    *X_W = X;
    return true;
  }

  /// Robust Gauss-Newton on T_WtoC0 (left perturbation: X_C0 <- Exp(dth) X_C0 + dp, so that
  /// d X_C0 = [-[X_C0]x, I] [dth; dp]). Returns the number of observations within `gate`.
  int refinePose(const std::vector<PoseObs>& obs, double gate, int iterations, Pose* T) const {
    Pose cur = *T;
    for (int it = 0; it < iterations; ++it) {
      Mat6 H = Mat6::Zero();
      Vec6 b = Vec6::Zero();
      int used = 0;
      for (const PoseObs& o : obs) {
        const Vec3 Xc0 = cur * o.X_W;
        Vec2 r;
        Mat23 J;
        if (!residual(Xc0, o.cam, o.uv, &r, &J)) continue;
        const double e = r.norm();
        if (e > gate) continue;
        Eigen::Matrix<double, 2, 6> Jx;
        Jx.leftCols<3>() = -J * core::skew(Xc0);
        Jx.rightCols<3>() = J;
        const double w = huberWeight(e, opt_.huber_px);
        H += w * Jx.transpose() * Jx;
        b += w * Jx.transpose() * r;
        ++used;
      }
      if (used < 3) break;
      const Vec6 dx = H.ldlt().solve(b);
      if (!dx.allFinite()) break;
      const Mat3 dR = core::expSO3(dx.head<3>());
      cur = Pose(Mat3(dR * cur.R()), Vec3(dR * cur.p + dx.tail<3>()));
      if (dx.norm() < 1e-12) break;
    }
    *T = cur;
    return countInliers(obs, cur, gate);
  }

  int countInliers(const std::vector<PoseObs>& obs, const Pose& T, double gate) const {
    int n = 0;
    for (const PoseObs& o : obs) {
      Vec2 r;
      if (residual(T * o.X_W, o.cam, o.uv, &r, nullptr) && r.norm() <= gate) ++n;
    }
    return n;
  }

  /// Two-ray least squares lambda0 b0 - lambda1 R b1 = p_C1inC0, then Gauss-Newton on the pixel
  /// error of both cameras; checks depth and pixel error in both.
  bool triangulate(const Vec2& uv0, const Vec2& uv1, Vec3* X_C0) const {
    Vec2 xn0, xn1;
    if (!model_[0]->undistort(uv0, &xn0) || !model_[1]->undistort(uv1, &xn1)) return false;
    if (!xn0.allFinite() || !xn1.allFinite()) return false;
    const Pose T_C1toC0 = T_C0toC_[1].inverse();
    const Vec3 b0(xn0.x(), xn0.y(), 1.0);
    const Vec3 b1 = T_C1toC0.R() * Vec3(xn1.x(), xn1.y(), 1.0);
    Eigen::Matrix<double, 3, 2> A;
    A.col(0) = b0;
    A.col(1) = -b1;
    const Eigen::Matrix2d AtA = A.transpose() * A;
    // det = |b0|^2 |b1|^2 sin^2(angle): near-parallel rays carry no depth.
    if (!(AtA.determinant() > 1e-10 * b0.squaredNorm() * b1.squaredNorm())) return false;
    const Eigen::Vector2d lambda = AtA.ldlt().solve(A.transpose() * T_C1toC0.p);
    if (!(lambda(0) > 0.0) || !(lambda(1) > 0.0)) return false;
    Vec3 X = 0.5 * (lambda(0) * b0 + T_C1toC0.p + lambda(1) * b1);
    const Pose I;
    const std::vector<PointObs> obs = {{&I, 0, uv0}, {&I, 1, uv1}};
    if (!refinePoint(obs, 1e9, 5, &X)) return false;
    for (int c = 0; c < 2; ++c) {
      const Vec3 Xc = T_C0toC_[c] * X;
      if (Xc.z() < opt_.min_depth || Xc.z() > opt_.max_depth) return false;
      Vec2 r;
      if (!residual(X, c, obs[c].uv, &r, nullptr) || r.norm() > opt_.max_stereo_px) return false;
    }
    *X_C0 = X;
    return true;
  }

 private:
  const DynamicInitializerOptions& opt_;
  Pose T_C0toC_[2];
  Mat3 R_C0toC_[2];
  const core::CameraModel* model_[2];
};

double huberCost(double e, double k) { return e <= k ? e * e : 2.0 * k * e - k * k; }

/// Gyro relative rotations for the bundle adjustment: pair k -> k+1 predicts
/// dR_imu(bg) = dR0 Exp(J_bg (bg - bg0)) for dR_vis = R_IktoW^T R_Ik+1toW.
struct GyroPair {
  Mat3 dR0 = Mat3::Identity();
  Mat3 J_bg = Mat3::Zero();
  double sigma = 1.0;  ///< rad
};
struct GyroTerms {
  Mat3 R_ItoC0 = Mat3::Identity();
  Vec3 bg0 = Vec3::Zero();
  std::vector<GyroPair> pairs;  ///< size n - 1
  Vec3 bg = Vec3::Zero();       ///< in: start value, out: estimate
};

/// r = Log(dR_imu(bg)^T dR_vis) of pair k (T: world-to-left-camera poses).
Vec3 gyroResidual(const GyroTerms& g, const std::vector<Pose>& T, int k, const Vec3& bg,
                  Mat3* D = nullptr, Mat3* E = nullptr) {
  // R_ItoC0^T (R_k R_{k+1}^T) R_ItoC0: the vision relative rotation in the IMU frame.
  const Mat3& B = g.R_ItoC0;
  const Mat3 Dv = B.transpose() * (T[k].R() * T[k + 1].R().transpose()) * B;
  const Mat3 Ei = g.pairs[k].dR0 * core::expSO3(g.pairs[k].J_bg * (bg - g.bg0));
  if (D) *D = Dv;
  if (E) *E = Ei;
  return core::logSO3(Ei.transpose() * Dv);
}

/// Levenberg-Marquardt bundle adjustment of the poses of frames 1..n-1 and of all points (the
/// oldest frame is the gauge; stereo fixes the scale), optionally with the gyro relative
/// rotations and the gyro bias (`gyro`). Observations: those within `gate` px at the start,
/// Huber-weighted (IRLS). Normal equations reduced by the Schur complement on the points (3x3
/// blocks); the reduced system (6 (n-1) [+ 3] square) is solved densely. Why joint: alternating
/// intersection / resection converges far too slowly along the rotation / translation / depth
/// ambiguity of a short window (measured: still moving after 300 rounds). Why the gyro: even at
/// the optimum that ambiguity leaves 1-3 mrad and 5-10 mm per frame at 1 px noise, which the
/// gyro's relative rotations (~0.1 mrad) remove up to a bias ramp.
void bundleAdjust(const StereoGeometry& geo, double huber, double gate, int iterations,
                  std::vector<FrameData>* frames, std::map<uint64_t, Track>* tracks,
                  GyroTerms* gyro) {
  std::vector<FrameData>& fd = *frames;
  const int n = static_cast<int>(fd.size());
  const int nc = 6 * (n - 1);
  const int nr = nc + (gyro ? 3 : 0);
  if (nc <= 0) return;
  struct Point {
    Track* t;
    std::vector<const Obs*> obs;
  };
  std::vector<Point> pts;
  for (auto& [id, t] : *tracks) {
    if (!t.has_point) continue;
    Point p{&t, {}};
    for (const Obs& o : t.obs) {
      Vec2 r;
      if (geo.residual(fd[o.frame].T_WtoC0 * t.X_W, o.cam, o.uv, &r, nullptr) && r.norm() <= gate)
        p.obs.push_back(&o);
    }
    if (p.obs.size() >= 2) pts.push_back(std::move(p));
  }
  auto cost = [&](const std::vector<Pose>& T, const std::vector<Vec3>& X, const Vec3& bg) {
    double c = 0.0;
    for (size_t j = 0; j < pts.size(); ++j)
      for (const Obs* o : pts[j].obs) {
        Vec2 r;
        c += geo.residual(T[o->frame] * X[j], o->cam, o->uv, &r, nullptr)
                 ? huberCost(r.norm(), huber)
                 : 1e6;
      }
    if (gyro)
      for (int k = 0; k + 1 < n; ++k)
        c += (gyroResidual(*gyro, T, k, bg) / gyro->pairs[k].sigma).squaredNorm();
    return c;
  };
  std::vector<Pose> T(n);
  for (int k = 0; k < n; ++k) T[k] = fd[k].T_WtoC0;
  std::vector<Vec3> X(pts.size());
  for (size_t j = 0; j < pts.size(); ++j) X[j] = pts[j].t->X_W;
  Vec3 bg = gyro ? gyro->bg : Vec3::Zero();
  double c0 = cost(T, X, bg);
  double lambda = 1e-4;
  using Mat63 = Eigen::Matrix<double, 6, 3>;
  struct PointSystem {
    Mat3 Hpp = Mat3::Zero();
    Vec3 bp = Vec3::Zero();
    std::vector<std::pair<int, Mat63>> Hcp;  ///< (frame, d^2 / d pose d point)
  };
  for (int it = 0; it < iterations; ++it) {
    // Linearise. Convention: H dx = sum J^T W r with J the Jacobian of the prediction.
    Eigen::MatrixXd Hcc = Eigen::MatrixXd::Zero(nr, nr);
    Eigen::VectorXd bc = Eigen::VectorXd::Zero(nr);
    std::vector<PointSystem> ps(pts.size());
    for (size_t j = 0; j < pts.size(); ++j) {
      for (const Obs* o : pts[j].obs) {
        const Vec3 Xc0 = T[o->frame] * X[j];
        Vec2 r;
        Mat23 J;
        if (!geo.residual(Xc0, o->cam, o->uv, &r, &J)) continue;
        const double w = huberWeight(r.norm(), huber);
        const Mat23 JX = J * T[o->frame].R();
        ps[j].Hpp += w * JX.transpose() * JX;
        ps[j].bp += w * JX.transpose() * r;
        if (o->frame == 0) continue;
        Eigen::Matrix<double, 2, 6> JT;
        JT.leftCols<3>() = -J * core::skew(Xc0);
        JT.rightCols<3>() = J;
        const int c = 6 * (o->frame - 1);
        Hcc.block<6, 6>(c, c) += w * JT.transpose() * JT;
        bc.segment<6>(c) += w * JT.transpose() * r;
        const Mat63 Hcp = w * JT.transpose() * JX;
        auto f = std::find_if(ps[j].Hcp.begin(), ps[j].Hcp.end(),
                              [&](const auto& e) { return e.first == o->frame; });
        if (f == ps[j].Hcp.end())
          ps[j].Hcp.emplace_back(o->frame, Hcp);
        else
          f->second += Hcp;
      }
    }
    if (gyro) {
      // r = Log(E^T D), D = A R_k R_{k+1}^T A^T (A = R_ItoC0^T), left perturbations of R_k:
      //   dr/d dth_k = Jr^-1(r) D^T A,  dr/d dth_{k+1} = -Jr^-1(r) A,
      //   dr/d bg = -Jr^-1(r) (E^T D)^T J_bg.
      // With J = -dr/dx, r(x + dx) ~ r - J dx: the same form as the reprojection rows.
      const Mat3 A = gyro->R_ItoC0.transpose();
      for (int k = 0; k + 1 < n; ++k) {
        Mat3 D, E;
        const Vec3 r = gyroResidual(*gyro, T, k, bg, &D, &E);
        const Mat3 Jri = core::rightJacobianInvSO3(r);
        Eigen::Matrix<double, 3, Eigen::Dynamic> J = Eigen::MatrixXd::Zero(3, nr);
        if (k >= 1) J.block<3, 3>(0, 6 * (k - 1)) = -Jri * D.transpose() * A;
        J.block<3, 3>(0, 6 * k) = Jri * A;
        J.block<3, 3>(0, nc) = Jri * (E.transpose() * D).transpose() * gyro->pairs[k].J_bg;
        const double w = 1.0 / (gyro->pairs[k].sigma * gyro->pairs[k].sigma);
        Hcc += w * J.transpose() * J;
        bc += w * J.transpose() * r;
      }
    }
    bool accepted = false;
    for (int trial = 0; trial < 6 && !accepted; ++trial) {
      Eigen::MatrixXd S = Hcc;
      S.diagonal() += lambda * Hcc.diagonal() + Eigen::VectorXd::Constant(nr, 1e-12);
      Eigen::VectorXd b = bc;
      std::vector<Mat3> Hinv(pts.size());
      std::vector<bool> solve_point(pts.size(), false);
      for (size_t j = 0; j < pts.size(); ++j) {
        Mat3 H = ps[j].Hpp;
        H.diagonal() += lambda * ps[j].Hpp.diagonal();
        Eigen::SelfAdjointEigenSolver<Mat3> es(H);
        if (!(es.eigenvalues()(0) > 1e-9 * es.eigenvalues()(2)) || !(es.eigenvalues()(0) > 0.0))
          continue;  // degenerate point: held fixed this iteration
        solve_point[j] = true;
        Hinv[j] = es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() *
                  es.eigenvectors().transpose();
        for (const auto& [k1, H1] : ps[j].Hcp) {
          const Mat63 H1Hinv = H1 * Hinv[j];
          b.segment<6>(6 * (k1 - 1)) -= H1Hinv * ps[j].bp;
          for (const auto& [k2, H2] : ps[j].Hcp)
            S.block<6, 6>(6 * (k1 - 1), 6 * (k2 - 1)) -= H1Hinv * H2.transpose();
        }
      }
      const Eigen::VectorXd dc = S.ldlt().solve(b);
      if (!dc.allFinite()) {
        lambda *= 10.0;
        continue;
      }
      std::vector<Pose> T2 = T;
      std::vector<Vec3> X2 = X;
      for (int k = 1; k < n; ++k) {
        const Vec6 d = dc.segment<6>(6 * (k - 1));
        const Mat3 dR = core::expSO3(d.head<3>());
        T2[k] = Pose(Mat3(dR * T[k].R()), Vec3(dR * T[k].p + d.tail<3>()));
      }
      for (size_t j = 0; j < pts.size(); ++j) {
        if (!solve_point[j]) continue;
        Vec3 rhs = ps[j].bp;
        for (const auto& [k, H] : ps[j].Hcp) rhs -= H.transpose() * dc.segment<6>(6 * (k - 1));
        X2[j] += Hinv[j] * rhs;
      }
      const Vec3 bg2 = gyro ? Vec3(bg + dc.segment<3>(nc)) : bg;
      const double c1 = cost(T2, X2, bg2);
      if (c1 < c0) {
        accepted = true;
        const bool converged = c0 - c1 < 1e-10 * c0;
        T.swap(T2);
        X.swap(X2);
        bg = bg2;
        c0 = c1;
        lambda = std::max(lambda / 10.0, 1e-9);
        if (converged) it = iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) break;
  }
  for (int k = 1; k < n; ++k) fd[k].T_WtoC0 = T[k];
  for (size_t j = 0; j < pts.size(); ++j) pts[j].t->X_W = X[j];
  if (gyro) gyro->bg = bg;
}

/// IMU samples covering [t0, t1], linearly interpolated at both ends; the first / last sample may
/// be held for up to `hold` seconds.
bool collectImu(const std::deque<ImuSample>& buf, double t0, double t1, double hold,
                std::vector<ImuSample>* seq) {
  seq->clear();
  if (buf.empty() || buf.front().t > t0 + hold || buf.back().t < t1 - hold) return false;
  auto at = [&](double t) {
    if (t <= buf.front().t) {
      ImuSample m = buf.front();
      m.t = t;
      return m;
    }
    if (t >= buf.back().t) {
      ImuSample m = buf.back();
      m.t = t;
      return m;
    }
    auto hi = std::lower_bound(buf.begin(), buf.end(), t,
                               [](const ImuSample& s, double v) { return s.t < v; });
    auto lo = hi - 1;
    const double s = (t - lo->t) / (hi->t - lo->t);
    ImuSample m;
    m.t = t;
    m.w = (1.0 - s) * lo->w + s * hi->w;
    m.a = (1.0 - s) * lo->a + s * hi->a;
    return m;
  };
  seq->push_back(at(t0));
  auto it = std::upper_bound(buf.begin(), buf.end(), t0,
                             [](double v, const ImuSample& s) { return v < s.t; });
  for (; it != buf.end() && it->t < t1; ++it) seq->push_back(*it);
  seq->push_back(at(t1));
  for (size_t i = 1; i < seq->size(); ++i)
    if ((*seq)[i].t - (*seq)[i - 1].t > 0.1) return false;  // a gap: not a usable stream
  return true;
}

struct Preintegrated {
  double dt = 0.0;
  Mat3 dR = Mat3::Identity();
  Vec3 dp = Vec3::Zero();
  Vec3 dv = Vec3::Zero();
  Mat3 J_bg = Mat3::Zero();  ///< d Log(dR) (right perturbation) / d bg
  Mat3 J_p_ba = Mat3::Zero();  ///< d dp / d ba (first-order, from the same Phi)
  Mat3 J_v_ba = Mat3::Zero();  ///< d dv / d ba
};

/// The filter's discrete IMU model (Propagator::step) from the identity with zero gravity and
/// ba = 0: dR, dp, dv in the IMU frame of the first sample.
Preintegrated preintegrate(const std::vector<ImuSample>& seq, const Vec3& bg) {
  Preintegrated out;
  ImuState x;
  x.t = seq.front().t;
  x.bg = bg;
  Mat15 Phi_tot = Mat15::Identity(), Phi;
  for (size_t i = 1; i < seq.size(); ++i) {
    if (!(seq[i].t > seq[i - 1].t)) continue;
    x = Propagator::step(x, seq[i - 1], seq[i], 0.0, nullptr, &Phi, nullptr);
    Phi_tot = (Phi * Phi_tot).eval();
  }
  out.dt = seq.back().t - seq.front().t;
  out.dR = x.R_ItoG();
  out.dp = x.p_IinG;
  out.dv = x.v_IinG;
  out.J_bg = Phi_tot.block<3, 3>(0, 9);
  out.J_p_ba = Phi_tot.block<3, 3>(3, 12);
  out.J_v_ba = Phi_tot.block<3, 3>(6, 12);
  return out;
}

}  // namespace

bool DynamicInitializer::initialize(const std::deque<core::ImuSample>& imu,
                                    const std::deque<InitFrame>& frames,
                                    const core::RigCalibration& rig, ImuState* imu_state, Mat15* P0,
                                    std::string* why, DynamicInitReport* report) const {
  DynamicInitReport rep;
  char msg[160];
  auto fail = [&](const char* m) {
    if (why) *why = m;
    if (report) *report = rep;
    return false;
  };
  const double gravity = rig.imu.gravity_magnitude;

  // ---- Frame selection: the newest `window` seconds, subsampled to at most max_frames.
  if (frames.empty()) return fail("no frames buffered");
  const double t_new = frames.back().t_cam;
  if (!std::isfinite(t_new)) return fail("newest frame time is not finite");
  std::vector<size_t> idx;
  for (size_t i = frames.size(); i-- > 0;) {
    const double t = frames[i].t_cam;
    if (!std::isfinite(t)) return fail("frame time is not finite");
    if (t < t_new - opt_.window) break;
    if (!idx.empty() && !(t < frames[idx.back()].t_cam)) return fail("frames not in time order");
    idx.push_back(i);
  }
  std::reverse(idx.begin(), idx.end());
  if (static_cast<int>(idx.size()) < opt_.min_frames) {
    std::snprintf(msg, sizeof msg, "too few frames in the window (%zu < %d)", idx.size(),
                  opt_.min_frames);
    return fail(msg);
  }
  if (static_cast<int>(idx.size()) > opt_.max_frames) {
    std::vector<size_t> sub;
    const int m = opt_.max_frames;
    for (int j = 0; j < m; ++j)
      sub.push_back(idx[static_cast<size_t>(
          std::lround(static_cast<double>(j) * (idx.size() - 1) / (m - 1)))]);
    idx = sub;
  }
  const int n = static_cast<int>(idx.size());
  rep.frames = n;
  rep.span = frames[idx.back()].t_cam - frames[idx.front()].t_cam;
  if (rep.span < opt_.min_span) return fail("frames span too short a time");

  // ---- IMU coverage (checked before the vision work: cheap).
  const double shift = rig.timeshift_cam_imu;
  std::vector<ImuSample> seq;
  if (!collectImu(imu, frames[idx.front()].t_cam + shift, frames[idx.back()].t_cam + shift,
                  opt_.max_imu_extrapolation, &seq))
    return fail("IMU data does not cover the frame window");

  // ---- Per-frame observations and stereo points.
  const StereoGeometry geo(rig, opt_);
  std::vector<FrameData> fd(n);
  for (int k = 0; k < n; ++k) {
    const InitFrame& f = frames[idx[k]];
    fd[k].t_cam = f.t_cam;
    fd[k].t_imu = f.t_cam + shift;
    for (const FeatureObservation& o : f.obs) {
      if ((o.cam != 0 && o.cam != 1) || !o.uv.allFinite() || !(std::abs(o.t - f.t_cam) <= 1e-9))
        continue;
      StereoUv& s = fd[k].uv[o.id];
      s.uv[o.cam] = o.uv;
      s.has[o.cam] = true;
    }
    for (const auto& [id, s] : fd[k].uv) {
      Vec3 X;
      if (s.count() == 2 && geo.triangulate(s.uv[0], s.uv[1], &X)) fd[k].stereo[id] = X;
    }
  }
  if (static_cast<int>(fd[0].stereo.size()) < opt_.min_stereo_features) {
    std::snprintf(msg, sizeof msg, "too few stereo features in the oldest frame (%zu < %d)",
                  fd[0].stereo.size(), opt_.min_stereo_features);
    return fail(msg);
  }

  // ---- Incremental stereo SfM in W = left camera of the oldest frame.
  std::map<uint64_t, Track> tracks;
  auto addFrameObservations = [&](int k) {
    for (const auto& [id, s] : fd[k].uv)
      for (int c = 0; c < 2; ++c)
        if (s.has[c]) tracks[id].obs.push_back({k, c, s.uv[c]});
    const Pose T_C0toW = fd[k].T_WtoC0.inverse();
    for (const auto& [id, X] : fd[k].stereo) {
      Track& t = tracks[id];
      if (!t.has_point) {
        t.X_W = T_C0toW * X;
        t.has_point = true;
      }
    }
  };
  auto poseObservations = [&](int k) {
    std::vector<PoseObs> po;
    for (const auto& [id, s] : fd[k].uv) {
      auto it = tracks.find(id);
      if (it == tracks.end() || !it->second.has_point) continue;
      for (int c = 0; c < 2; ++c)
        if (s.has[c]) po.push_back({it->second.X_W, c, s.uv[c]});
    }
    return po;
  };
  auto refineTrack = [&](Track& t, double gate, int max_frame) {
    std::vector<PointObs> po;
    for (const Obs& o : t.obs)
      if (o.frame <= max_frame) po.push_back({&fd[o.frame].T_WtoC0, o.cam, o.uv});
    Vec3 X = t.X_W;
    if (geo.refinePoint(po, gate, 5, &X)) t.X_W = X;
  };
  // Inlier features of frame k: features with every observation of this frame within inlier_px.
  auto frameInliers = [&](int k) {
    int count = 0;
    for (const auto& [id, s] : fd[k].uv) {
      auto it = tracks.find(id);
      if (it == tracks.end() || !it->second.has_point) continue;
      bool ok = true;
      for (int c = 0; c < 2 && ok; ++c) {
        if (!s.has[c]) continue;
        Vec2 r;
        ok = geo.residual(fd[k].T_WtoC0 * it->second.X_W, c, s.uv[c], &r, nullptr) &&
             r.norm() <= opt_.inlier_px;
      }
      count += ok;
    }
    return count;
  };

  std::mt19937_64 rng(0x5eed1u);
  fd[0].T_WtoC0 = Pose();
  addFrameObservations(0);
  for (int k = 1; k < n; ++k) {
    const std::vector<PoseObs> po = poseObservations(k);
    // 3D-3D pairs (map point, this frame's stereo point) for the minimal hypotheses.
    std::vector<Vec3> src, dst;
    for (const auto& [id, X] : fd[k].stereo) {
      auto it = tracks.find(id);
      if (it != tracks.end() && it->second.has_point) {
        src.push_back(it->second.X_W);
        dst.push_back(X);
      }
    }
    Pose best = fd[k - 1].T_WtoC0;  // constant-pose hypothesis
    int best_n = geo.countInliers(po, best, opt_.inlier_px);
    if (src.size() >= 3) {
      for (int it = 0; it < opt_.ransac_iterations; ++it) {
        const size_t m = src.size();
        const size_t a = rng() % m, b = rng() % m, c = rng() % m;
        if (a == b || b == c || a == c) continue;
        if ((src[b] - src[a]).cross(src[c] - src[a]).norm() < 1e-4) continue;  // collinear
        Eigen::Matrix3d S, D;
        S << src[a], src[b], src[c];
        D << dst[a], dst[b], dst[c];
        const Eigen::Matrix4d T = Eigen::umeyama(S, D, false);  // D = R S + t
        if (!T.allFinite()) continue;
        const Pose hyp(Mat3(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>()));
        const int cnt = geo.countInliers(po, hyp, opt_.inlier_px);
        if (cnt > best_n) {
          best_n = cnt;
          best = hyp;
        }
      }
    }
    geo.refinePose(po, 2.0 * opt_.inlier_px, 10, &best);
    geo.refinePose(po, opt_.inlier_px, 10, &best);
    fd[k].T_WtoC0 = best;
    const int inl = frameInliers(k);
    if (inl < opt_.min_pose_inliers) {
      std::snprintf(msg, sizeof msg, "frame %d of %d: only %d pose inliers (< %d)", k, n, inl,
                    opt_.min_pose_inliers);
      return fail(msg);
    }
    addFrameObservations(k);
    for (const auto& [id, s] : fd[k].uv) {
      auto it = tracks.find(id);
      if (it != tracks.end() && it->second.has_point)
        refineTrack(it->second, 2.0 * opt_.inlier_px, k);
    }
  }
  // Motion, checked on the incremental poses already (a resting rig in dynamic mode costs no
  // bundle adjustment); the report gets the refined values below.
  auto motion = [&] {
    const Pose T_CntoC0 = fd[n - 1].T_WtoC0.inverse();  // W = C0 of the oldest frame
    rep.translation = T_CntoC0.p.norm();
    rep.rotation = core::logSO3(T_CntoC0.R()).norm();
  };
  motion();
  if (rep.translation < opt_.min_translation && rep.rotation < opt_.min_rotation) {
    std::snprintf(msg, sizeof msg, "too little motion (%.3f m, %.2f deg)", rep.translation,
                  rep.rotation * 180.0 / M_PI);
    return fail(msg);
  }

  // Joint refinement (vision only): first with a loose gate (points that drifted during the
  // incremental pass come back), then with the inlier gate.
  for (int r = 0; r < opt_.refine_rounds; ++r) {
    const double gate = r + 1 < opt_.refine_rounds ? 2.0 * opt_.inlier_px : opt_.inlier_px;
    bundleAdjust(geo, opt_.huber_px, gate, opt_.ba_iterations, &fd, &tracks, nullptr);
  }

  // ---- Gyro bias from the vision relative rotations (linear, re-integrated), then the bundle
  // adjustment again with the gyro's relative rotations and the bias as unknowns.
  const Pose T_ItoC0 = rig.cam[0].T_CtoI.inverse();
  std::vector<Pose> T_ItoW(n);
  auto imuPoses = [&] {
    for (int k = 0; k < n; ++k) T_ItoW[k] = fd[k].T_WtoC0.inverse() * T_ItoC0;
  };
  imuPoses();
  std::vector<std::vector<ImuSample>> pair_seq(n - 1);
  for (int k = 0; k + 1 < n; ++k)
    if (!collectImu(imu, fd[k].t_imu, fd[k + 1].t_imu, opt_.max_imu_extrapolation, &pair_seq[k]))
      return fail("IMU data does not cover the frame window");
  Vec3 bg = Vec3::Zero();
  std::vector<Preintegrated> pre(n - 1);
  for (int iter = 0; iter < 3; ++iter) {
    Mat3 H = Mat3::Zero();
    Vec3 b = Vec3::Zero();
    for (int k = 0; k + 1 < n; ++k) {
      pre[k] = preintegrate(pair_seq[k], bg);
      const Mat3 dR_vis = T_ItoW[k].R().transpose() * T_ItoW[k + 1].R();
      const Vec3 r = core::logSO3(pre[k].dR.transpose() * dR_vis);
      H += pre[k].J_bg.transpose() * pre[k].J_bg;
      b += pre[k].J_bg.transpose() * r;
    }
    const Vec3 dbg = H.ldlt().solve(b);
    if (!dbg.allFinite()) return fail("gyro bias least squares is singular");
    bg += dbg;
  }
  if (opt_.gyro_in_ba) {
    GyroTerms gt;
    gt.R_ItoC0 = T_ItoC0.R();
    gt.bg0 = gt.bg = bg;
    const double sg = rig.imu.gyroscope_noise_density;
    for (int k = 0; k + 1 < n; ++k) {
      pre[k] = preintegrate(pair_seq[k], bg);
      GyroPair gp;
      gp.dR0 = pre[k].dR;
      gp.J_bg = pre[k].J_bg;
      gp.sigma = std::sqrt(sg * sg * pre[k].dt + opt_.sigma_gyro_floor * opt_.sigma_gyro_floor);
      gt.pairs.push_back(gp);
    }
    bundleAdjust(geo, opt_.huber_px, opt_.inlier_px, opt_.ba_iterations, &fd, &tracks, &gt);
    bg = gt.bg;
    imuPoses();
  }

  double se = 0.0;
  int ne = 0;
  rep.min_inliers = 1 << 30;
  for (const auto& [id, t] : tracks) {
    if (!t.has_point) continue;
    ++rep.map_points;
    for (const Obs& o : t.obs) {
      Vec2 r;
      if (geo.residual(fd[o.frame].T_WtoC0 * t.X_W, o.cam, o.uv, &r, nullptr) &&
          r.norm() <= opt_.inlier_px) {
        se += r.squaredNorm();
        ne += 2;
      }
    }
  }
  for (int k = 0; k < n; ++k) rep.min_inliers = std::min(rep.min_inliers, frameInliers(k));
  rep.reproj_rms_px = ne ? std::sqrt(se / ne) : 0.0;
  if (rep.min_inliers < opt_.min_pose_inliers) {
    std::snprintf(msg, sizeof msg, "only %d inlier features in a frame after refinement (< %d)",
                  rep.min_inliers, opt_.min_pose_inliers);
    return fail(msg);
  }
  if (!(rep.reproj_rms_px <= opt_.max_reproj_rms_px)) {
    std::snprintf(msg, sizeof msg, "reprojection RMS %.2f px above %.2f px", rep.reproj_rms_px,
                  opt_.max_reproj_rms_px);
    return fail(msg);
  }
  motion();
  double sr = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    pre[k] = preintegrate(pair_seq[k], bg);
    const Mat3 dR_vis = T_ItoW[k].R().transpose() * T_ItoW[k + 1].R();
    sr += core::logSO3(pre[k].dR.transpose() * dR_vis).squaredNorm();
  }
  rep.rotation_residual = std::sqrt(sr / (n - 1));
  if (!(rep.rotation_residual <= opt_.max_rotation_residual)) {
    std::snprintf(msg, sizeof msg, "IMU / vision rotation residual %.4f rad above %.4f rad",
                  rep.rotation_residual, opt_.max_rotation_residual);
    return fail(msg);
  }

  // ---- Velocities, gravity (and ba) in W: linear least squares, then |g| known.
  // Unknowns [v_0..v_{n-1} (3n), g_W (3), ba (3, when estimated)]. With ba, dp = dp0 + J_p_ba ba
  // and dv = dv0 + J_v_ba ba (first order about ba = 0; |ba| ~ 0.05 m/s^2 makes the second order
  // negligible), and a zero-mean prior row ba / sigma_ba: on a drive without rotation ba and the
  // tilt are not separable (a ba of g * 1 deg looks like 1 deg of tilt), and the prior keeps the
  // solve well posed; over a 2 s hand-held window ignoring ba (~0.04 m/s^2) costs ~2 cm/s of
  // velocity error at the newest frame.
  const int nv = 3 * n;
  const int nb = opt_.estimate_ba ? 3 : 0;
  const int ng = nv;       // first gravity column
  const int nba = nv + 3;  // first ba column
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6 * (n - 1) + nb, nv + 3 + nb);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(A.rows());
  const double sa = rig.imu.accelerometer_noise_density;
  for (int k = 0; k + 1 < n; ++k) {
    const double dt = pre[k].dt;
    const Mat3 Rk = T_ItoW[k].R();
    const double wp = 1.0 / opt_.sigma_vision_position;
    // Without ba in the unknowns its prior enters the velocity rows as noise.
    const double sb = opt_.estimate_ba ? 0.0 : opt_.sigma_ba;
    const double wv = 1.0 / std::sqrt(sa * sa * dt + sb * sb * dt * dt + 1e-12);
    const int r0 = 6 * k;
    // p_{k+1} - p_k - R_k dp0 = v_k dt + g dt^2 / 2 + R_k J_p_ba ba
    A.block<3, 3>(r0, 3 * k) = wp * dt * Mat3::Identity();
    A.block<3, 3>(r0, ng) = wp * 0.5 * dt * dt * Mat3::Identity();
    y.segment<3>(r0) = wp * (T_ItoW[k + 1].p - T_ItoW[k].p - Rk * pre[k].dp);
    // R_k dv0 = v_{k+1} - v_k - g dt - R_k J_v_ba ba
    A.block<3, 3>(r0 + 3, 3 * (k + 1)) = wv * Mat3::Identity();
    A.block<3, 3>(r0 + 3, 3 * k) = -wv * Mat3::Identity();
    A.block<3, 3>(r0 + 3, ng) = -wv * dt * Mat3::Identity();
    y.segment<3>(r0 + 3) = wv * Rk * pre[k].dv;
    if (nb) {
      A.block<3, 3>(r0, nba) = wp * Rk * pre[k].J_p_ba;
      A.block<3, 3>(r0 + 3, nba) = -wv * Rk * pre[k].J_v_ba;
    }
  }
  if (nb) A.block<3, 3>(6 * (n - 1), nba) = Mat3::Identity() / opt_.sigma_ba;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < A.cols()) return fail("velocity / gravity least squares is rank deficient");
  Eigen::VectorXd x = qr.solve(y);
  if (!x.allFinite()) return fail("velocity / gravity solution is not finite");
  rep.gravity_magnitude = x.segment<3>(ng).norm();
  if (!(std::abs(rep.gravity_magnitude - gravity) <= opt_.max_gravity_error)) {
    std::snprintf(msg, sizeof msg, "gravity magnitude %.3f m/s^2, expected %.3f +- %.3f",
                  rep.gravity_magnitude, gravity, opt_.max_gravity_error);
    return fail(msg);
  }
  // |g| known: g = |g| (b + B dg), the unknowns [v, dg (2), ba] re-solved a few times.
  Vec3 gdir = x.segment<3>(ng).normalized();
  Eigen::MatrixXd Ar(A.rows(), nv + 2 + nb);
  Ar.leftCols(nv) = A.leftCols(nv);
  if (nb) Ar.rightCols(nb) = A.rightCols(nb);
  for (int it = 0; it < 4; ++it) {
    // Tangent basis of the current direction.
    Vec3 tmp = std::abs(gdir.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    Eigen::Matrix<double, 3, 2> B;
    B.col(0) = (tmp - gdir * gdir.dot(tmp)).normalized();
    B.col(1) = gdir.cross(B.col(0));
    Ar.middleCols<2>(nv) = A.middleCols<3>(ng) * gravity * B;
    const Eigen::VectorXd yr = y - A.middleCols<3>(ng) * (gravity * gdir);
    const Eigen::VectorXd xr = Ar.colPivHouseholderQr().solve(yr);
    if (!xr.allFinite()) return fail("gravity refinement is not finite");
    gdir = (gdir + B * xr.segment<2>(nv)).normalized();
  }
  const Vec3 g_W = gravity * gdir;
  {
    Eigen::MatrixXd Af(A.rows(), nv + nb);
    Af.leftCols(nv) = A.leftCols(nv);
    if (nb) Af.rightCols(nb) = A.rightCols(nb);
    const Eigen::VectorXd xf = Af.colPivHouseholderQr().solve(y - A.middleCols<3>(ng) * g_W);
    x.head(nv) = xf.head(nv);
    if (nb) x.tail(nb) = xf.tail(nb);
  }
  if (!x.allFinite()) return fail("velocity solution is not finite");
  const Vec3 ba = nb ? Vec3(x.tail<3>()) : Vec3::Zero();

  // ---- Output at the newest frame, G gravity-aligned (z up), yaw as the static initialiser.
  const Mat3 R_INtoW = T_ItoW[n - 1].R();
  const Mat3 R_GtoI = gravityAlignedR_GtoI(-(R_INtoW.transpose() * gdir));
  const Mat3 R_ItoG = R_GtoI.transpose();
  const Mat3 R_WtoG = R_ItoG * R_INtoW.transpose();
  ImuState s;
  s.t = fd[n - 1].t_imu;
  s.q_ItoG = Quat(R_ItoG).normalized();
  s.v_IinG = R_WtoG * x.segment<3>(3 * (n - 1));
  s.bg = bg;
  s.ba = ba;
  if (!s.q_ItoG.coeffs().allFinite() || !s.v_IinG.allFinite() || !s.bg.allFinite() ||
      !s.ba.allFinite())
    return fail("non-finite initial state");
  *imu_state = s;
  *P0 = gravityAlignedPrior(R_GtoI, opt_.sigma_tilt, opt_.sigma_yaw, opt_.sigma_position,
                            opt_.sigma_velocity, opt_.sigma_bg, opt_.sigma_ba);
  rep.g_W = g_W;
  for (int k = 0; k < n; ++k) {
    rep.t_imu.push_back(fd[k].t_imu);
    rep.T_ItoW.push_back(T_ItoW[k]);
    rep.v_IinW.push_back(x.segment<3>(3 * k));
  }
  if (why) why->clear();
  if (report) *report = rep;
  return true;
}

}  // namespace esvio::msckf
