#include "estimator/core/camera.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>

namespace esvio::core {

namespace {

// Below this radius the equidistant model's theta_d / r and its radial derivative are evaluated by
// their Taylor series: the closed forms divide by r (and r^2), which is 0/0 at the optical axis.
// With theta = atan(r) = r - r^3/3 + O(r^5) and theta_d = theta (1 + k1 theta^2 + ...):
//   s(r) = theta_d / r = 1 + (k1 - 1/3) r^2 + O(r^4),   (ds/dr) / r = 2 (k1 - 1/3) + O(r^2).
// At r < 1e-6 the dropped O(r^4) terms are ~1e-24, far below double precision of s ~ 1.
constexpr double kEquiSmallRadius = 1e-6;

// Radial-tangential (Kalibr "radtan", OpenCV's 4-coefficient model):
//   r^2 = x^2 + y^2,  rad = 1 + k1 r^2 + k2 r^4
//   xd = x rad + 2 p1 x y + p2 (r^2 + 2 x^2)
//   yd = y rad + p1 (r^2 + 2 y^2) + 2 p2 x y
Vec2 distortRadTan(const Vec2& xn, const Vec4& D, Mat22* J_xn, Mat24* J_D) {
  const double k1 = D[0], k2 = D[1], p1 = D[2], p2 = D[3];
  const double x = xn.x(), y = xn.y();
  const double xx = x * x, yy = y * y, xy = x * y;
  const double r2 = xx + yy;
  const double rad = 1.0 + r2 * (k1 + k2 * r2);
  const Vec2 xd(x * rad + 2.0 * p1 * xy + p2 * (r2 + 2.0 * xx),
                y * rad + p1 * (r2 + 2.0 * yy) + 2.0 * p2 * xy);
  if (J_xn != nullptr) {
    // d(rad)/dx = 2 x (k1 + 2 k2 r^2), likewise for y.
    const double drad = k1 + 2.0 * k2 * r2;
    (*J_xn)(0, 0) = rad + 2.0 * xx * drad + 2.0 * p1 * y + 6.0 * p2 * x;
    (*J_xn)(0, 1) = 2.0 * xy * drad + 2.0 * p1 * x + 2.0 * p2 * y;
    (*J_xn)(1, 0) = (*J_xn)(0, 1);
    (*J_xn)(1, 1) = rad + 2.0 * yy * drad + 6.0 * p1 * y + 2.0 * p2 * x;
  }
  if (J_D != nullptr) {
    *J_D << x * r2, x * r2 * r2, 2.0 * xy, r2 + 2.0 * xx,  //
        y * r2, y * r2 * r2, r2 + 2.0 * yy, 2.0 * xy;
  }
  return xd;
}

// Equidistant (Kalibr "equidistant", OpenCV fisheye):
//   r = |xn|, theta = atan(r), theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   xd = s(r) xn with s = theta_d / r.
// Hence d(xd)/d(xn) = s I + ((ds/dr) / r) xn xn^T, ds/dr = (theta_d'(theta) / (1 + r^2) - s) / r.
Vec2 distortEquidistant(const Vec2& xn, const Vec4& D, Mat22* J_xn, Mat24* J_D) {
  const double k1 = D[0], k2 = D[1], k3 = D[2], k4 = D[3];
  const double r2 = xn.squaredNorm();
  const double r = std::sqrt(r2);
  const double th = std::atan(r);
  const double th2 = th * th, th4 = th2 * th2, th6 = th4 * th2, th8 = th4 * th4;
  const double poly = 1.0 + k1 * th2 + k2 * th4 + k3 * th6 + k4 * th8;
  const double thd = th * poly;
  double s, g, th_over_r;  // theta_d / r, (ds/dr) / r, theta / r
  if (r < kEquiSmallRadius) {
    s = 1.0 + (k1 - 1.0 / 3.0) * r2;
    g = 2.0 * (k1 - 1.0 / 3.0);
    th_over_r = 1.0 - r2 / 3.0;
  } else {
    s = thd / r;
    const double dthd_dth = 1.0 + 3.0 * k1 * th2 + 5.0 * k2 * th4 + 7.0 * k3 * th6 + 9.0 * k4 * th8;
    g = (dthd_dth / (1.0 + r2) - s) / r2;
    th_over_r = th / r;
  }
  if (J_xn != nullptr) *J_xn = s * Mat22::Identity() + g * xn * xn.transpose();
  if (J_D != nullptr) {
    // d(xd)/dk_i = xn (theta / r) theta^(2i).
    const Vec4 dthd_dk(th2, th4, th6, th8);
    J_D->row(0) = (xn.x() * th_over_r) * dthd_dk.transpose();
    J_D->row(1) = (xn.y() * th_over_r) * dthd_dk.transpose();
  }
  return s * xn;
}

}  // namespace

bool parseDistortionModel(const std::string& name, DistortionModel* out) {
  if (name == "radtan" || name == "plumb_bob" || name == "radial-tangential") {
    *out = DistortionModel::kRadTan;
    return true;
  }
  if (name == "equidistant" || name == "fisheye" || name == "equi") {
    *out = DistortionModel::kEquidistant;
    return true;
  }
  return false;
}

std::string toString(DistortionModel m) {
  switch (m) {
    case DistortionModel::kRadTan:
      return "radtan";
    case DistortionModel::kEquidistant:
      return "equidistant";
  }
  return "unknown";
}

CameraModel::CameraModel(int width, int height, const Vec4& intrinsics, DistortionModel model,
                         const Vec4& distortion)
    : width_(width), height_(height), F_(intrinsics), model_(model), D_(distortion) {}

std::string CameraModel::validate() const {
  // Field names follow Kalibr's camchain keys so that a message points at the yaml line.
  if (width_ <= 0 || height_ <= 0)
    return "resolution: width and height must be > 0 (got " + std::to_string(width_) + "x" +
           std::to_string(height_) + ")";
  if (!std::isfinite(F_[0]) || F_[0] <= 0.0) return "intrinsics: fx must be finite and > 0";
  if (!std::isfinite(F_[1]) || F_[1] <= 0.0) return "intrinsics: fy must be finite and > 0";
  if (!std::isfinite(F_[2])) return "intrinsics: cx must be finite";
  if (!std::isfinite(F_[3])) return "intrinsics: cy must be finite";
  if (model_ != DistortionModel::kRadTan && model_ != DistortionModel::kEquidistant)
    return "distortion_model: unknown";
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(D_[i]))
      return "distortion_coeffs: coefficient " + std::to_string(i) + " must be finite";
  return "";
}

Vec2 CameraModel::distort(const Vec2& xn, Mat22* H_xn, Mat24* H_F, Mat24* H_D) const {
  Mat22 J_xn;
  Mat24 J_D;
  Mat22* pJ_xn = H_xn != nullptr ? &J_xn : nullptr;
  Mat24* pJ_D = H_D != nullptr ? &J_D : nullptr;
  const Vec2 xd = model_ == DistortionModel::kRadTan ? distortRadTan(xn, D_, pJ_xn, pJ_D)
                                                     : distortEquidistant(xn, D_, pJ_xn, pJ_D);
  const double fx = F_[0], fy = F_[1];
  // uv = diag(fx, fy) xd + (cx, cy): the chain rule scales each row of the distortion Jacobians.
  if (H_xn != nullptr) {
    H_xn->row(0) = fx * J_xn.row(0);
    H_xn->row(1) = fy * J_xn.row(1);
  }
  if (H_D != nullptr) {
    H_D->row(0) = fx * J_D.row(0);
    H_D->row(1) = fy * J_D.row(1);
  }
  if (H_F != nullptr) *H_F << xd.x(), 0.0, 1.0, 0.0, 0.0, xd.y(), 0.0, 1.0;
  return Vec2(fx * xd.x() + F_[2], fy * xd.y() + F_[3]);
}

bool CameraModel::undistort(const Vec2& uv, Vec2* xn) const {
  // Solve d(xn) = xd* for xn, with xd* = K^-1 uv, by Newton's method (the system is square, so
  // Gauss-Newton reduces to Newton) with step halving so the residual never grows.
  const Vec2 target((uv.x() - F_[2]) / F_[0], (uv.y() - F_[3]) / F_[1]);
  if (!target.allFinite()) return false;
  const auto residual = [&](const Vec2& x, Mat22* J) -> Vec2 {
    return (model_ == DistortionModel::kRadTan ? distortRadTan(x, D_, J, nullptr)
                                               : distortEquidistant(x, D_, J, nullptr)) -
           target;
  };
  // Converged when the residual is at the rounding floor of evaluating d(); accepted when Newton
  // stalls (cannot reduce the residual further) at a residual that is still negligible.
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  const double tol_converged = 8.0 * kEps * (1.0 + target.norm());
  const double tol_accept = 1e-12 * (1.0 + target.norm());
  constexpr int kMaxIterations = 50;
  constexpr int kMaxHalvings = 20;

  Vec2 x = target;  // xd* is the solution for zero distortion, a good start near the centre
  Mat22 J;
  Vec2 e = residual(x, &J);
  bool converged = false;
  for (int it = 0; it < kMaxIterations && e.allFinite(); ++it) {
    if (e.norm() <= tol_converged) {
      converged = true;
      break;
    }
    const double det = J.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) break;
    const Vec2 step = -J.inverse() * e;
    double alpha = 1.0;
    Vec2 x_new = x + step;
    Mat22 J_new;
    Vec2 e_new = residual(x_new, &J_new);
    for (int h = 0; h < kMaxHalvings && !(e_new.norm() < e.norm()); ++h) {
      alpha *= 0.5;
      x_new = x + alpha * step;
      e_new = residual(x_new, &J_new);
    }
    if (!(e_new.norm() < e.norm())) {
      converged = e.norm() <= tol_accept;
      break;
    }
    x = x_new;
    e = e_new;
    J = J_new;
  }
  // A root where det(J) <= 0 lies beyond the fold of the distortion (e.g. large r with k1 < 0),
  // where the model is not one-to-one and no real ray maps there: reject it.
  if (!converged || !x.allFinite() || !(J.determinant() > 0.0)) return false;
  *xn = x;
  return true;
}

bool CameraModel::project(const Eigen::Vector3d& p_FinC, Vec2* uv, Mat23* H_p) const {
  const double Z = p_FinC.z();
  if (!(Z > 0.0) || !p_FinC.allFinite()) return false;
  const double iz = 1.0 / Z;
  const Vec2 xn(p_FinC.x() * iz, p_FinC.y() * iz);
  if (H_p == nullptr) {
    *uv = distort(xn);
    return true;
  }
  Mat22 H_xn;
  *uv = distort(xn, &H_xn);
  // d(xn)/d(p) = [1/Z 0 -X/Z^2; 0 1/Z -Y/Z^2]
  Mat23 dxn_dp;
  dxn_dp << iz, 0.0, -xn.x() * iz, 0.0, iz, -xn.y() * iz;
  *H_p = H_xn * dxn_dp;
  return true;
}

bool CameraModel::unproject(const Vec2& uv, Eigen::Vector3d* ray) const {
  Vec2 xn;
  if (!undistort(uv, &xn)) return false;
  *ray = Eigen::Vector3d(xn.x(), xn.y(), 1.0);
  return true;
}

}  // namespace esvio::core
