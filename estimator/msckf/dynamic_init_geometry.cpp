#include "estimator/msckf/dynamic_init_geometry.h"

#include <Eigen/Dense>
#include <cmath>

namespace esvio::msckf::dyninit {

using core::Mat23;
using core::Vec2;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

double huberWeight(double e, double k) { return e <= k ? 1.0 : k / e; }

double huberCost(double e, double k) { return e <= k ? e * e : 2.0 * k * e - k * k; }

StereoGeometry::StereoGeometry(const core::RigCalibration& rig, const DynamicInitializerOptions& o)
    : opt_(o) {
  T_C0toC_[0] = Pose();
  T_C0toC_[1] = rig.T_C0toC1();
  R_C0toC_[0] = Mat3::Identity();
  R_C0toC_[1] = T_C0toC_[1].R();
  model_[0] = &rig.cam[0].model;
  model_[1] = &rig.cam[1].model;
}

bool StereoGeometry::residual(const Vec3& X_C0, int cam, const Vec2& uv, Vec2* r, Mat23* H) const {
  const Vec3 X_C = T_C0toC_[cam] * X_C0;
  if (!(X_C.z() > 1e-3)) return false;
  Vec2 uv_hat;
  Mat23 H_p;
  if (!model_[cam]->project(X_C, &uv_hat, &H_p)) return false;
  *r = uv - uv_hat;
  if (H) *H = H_p * R_C0toC_[cam];
  return r->allFinite();
}

bool StereoGeometry::refinePoint(const std::vector<PointObs>& obs, double gate, int iterations,
                                 Vec3* X_W) const {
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

int StereoGeometry::refinePose(const std::vector<PoseObs>& obs, double gate, int iterations,
                               Pose* T) const {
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

int StereoGeometry::countInliers(const std::vector<PoseObs>& obs, const Pose& T,
                                 double gate) const {
  int n = 0;
  for (const PoseObs& o : obs) {
    Vec2 r;
    if (residual(T * o.X_W, o.cam, o.uv, &r, nullptr) && r.norm() <= gate) ++n;
  }
  return n;
}

bool StereoGeometry::triangulate(const Vec2& uv0, const Vec2& uv1, Vec3* X_C0) const {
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

}  // namespace esvio::msckf::dyninit
