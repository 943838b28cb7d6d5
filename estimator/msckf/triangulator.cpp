#include "estimator/msckf/triangulator.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "estimator/msckf/measurement.h"

namespace esvio::msckf {

std::string TriangulatorOptions::validate() const {
  if (!(min_depth > 0.0)) return "min_depth: must be > 0";
  if (!(max_depth > min_depth)) return "max_depth: must be > min_depth";
  if (!(max_condition > 1.0)) return "max_condition: must be > 1";
  if (!(max_reproj_px > 0.0)) return "max_reproj_px: must be > 0";
  if (!(min_parallax_rad >= 0.0)) return "min_parallax_rad: must be >= 0";
  if (max_iterations < 0) return "max_iterations: must be >= 0";
  return "";
}

const char* toString(TriangulationResult r) {
  switch (r) {
    case TriangulationResult::kOk: return "ok";
    case TriangulationResult::kTooFewObservations: return "too few observations";
    case TriangulationResult::kUndistortFailed: return "undistort failed";
    case TriangulationResult::kIllConditioned: return "ill-conditioned";
    case TriangulationResult::kLowParallax: return "low parallax";
    case TriangulationResult::kBadDepth: return "bad depth";
    case TriangulationResult::kLargeReprojection: return "large reprojection error";
  }
  return "?";
}

namespace {
struct Ray {
  Mat3 R_AtoC;
  Vec3 p_AinC;
  core::Vec2 xn;
  Vec3 bearing_G;
  const CameraState* cam;
  const Pose* T_ItoG;
  core::Vec2 uv;
};
}  // namespace

TriangulationResult Triangulator::triangulate(const State& s, const FeatureTrack& f,
                                              Vec3* p_FinG) const {
  std::vector<Ray> rays;
  rays.reserve(2 * f.obs.size());
  Pose T_AtoG;
  bool have_anchor = false;
  for (const auto& [t, so] : f.obs) {
    auto it = s.clones.find(t);
    if (it == s.clones.end()) continue;
    for (int c = 0; c < 2; ++c) {
      if (!so.has[c]) continue;
      const CameraState& cam = s.cam[c];
      core::Vec2 xn;
      if (!cam.model.undistort(so.uv[c], &xn)) return TriangulationResult::kUndistortFailed;
      const Pose T_CtoG = it->second.T_ItoG * cam.T_CtoI;
      if (!have_anchor) {
        T_AtoG = T_CtoG;
        have_anchor = true;
      }
      const Pose T_AtoC = T_CtoG.inverse() * T_AtoG;
      rays.push_back(Ray{T_AtoC.R(), T_AtoC.p, xn, T_CtoG.q * Vec3(xn.x(), xn.y(), 1.0).normalized(),
                         &cam, &it->second.T_ItoG, so.uv[c]});
    }
  }
  if (rays.size() < 2) return TriangulationResult::kTooFewObservations;

  // Parallax: the widest angle between any two bearings, compared through its cosine.
  const double cos_min_parallax = std::cos(opt_.min_parallax_rad);
  double min_cos = 1.0;
  for (size_t i = 0; i < rays.size(); ++i)
    for (size_t j = i + 1; j < rays.size(); ++j)
      min_cos = std::min(min_cos, rays[i].bearing_G.dot(rays[j].bearing_G));
  if (min_cos > cos_min_parallax) return TriangulationResult::kLowParallax;

  // Linear triangulation (two rows per ray, A X = b) through the 3x3 normal equations: the
  // condition number of A is sqrt(cond(A^T A)).
  Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
  Vec3 Atb = Vec3::Zero();
  for (const Ray& r : rays) {
    const Eigen::RowVector3d a0 = r.R_AtoC.row(0) - r.xn.x() * r.R_AtoC.row(2);
    const Eigen::RowVector3d a1 = r.R_AtoC.row(1) - r.xn.y() * r.R_AtoC.row(2);
    const double b0 = -(r.p_AinC.x() - r.xn.x() * r.p_AinC.z());
    const double b1 = -(r.p_AinC.y() - r.xn.y() * r.p_AinC.z());
    AtA.noalias() += a0.transpose() * a0 + a1.transpose() * a1;
    Atb += a0.transpose() * b0 + a1.transpose() * b1;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(AtA);
  const Vec3 ev = eig.eigenvalues();  // ascending
  if (!(ev(0) > 0.0) || std::sqrt(ev(2) / ev(0)) > opt_.max_condition)
    return TriangulationResult::kIllConditioned;
  const Vec3 X = eig.eigenvectors() * ((eig.eigenvectors().transpose() * Atb).cwiseQuotient(ev));
  if (!(X.z() > opt_.min_depth)) return TriangulationResult::kBadDepth;

  // Inverse-depth refinement in A (Levenberg-Marquardt with a simple damping schedule).
  Vec3 x(X.x() / X.z(), X.y() / X.z(), 1.0 / X.z());
  auto cost = [&](const Vec3& xx, Eigen::Matrix3d* JtJ, Vec3* Jtr) {
    double c = 0.0;
    if (JtJ) JtJ->setZero();
    if (Jtr) Jtr->setZero();
    for (const Ray& r : rays) {
      const Vec3 h = r.R_AtoC * Vec3(xx.x(), xx.y(), 1.0) + xx.z() * r.p_AinC;
      if (!(h.z() > 1e-9)) return std::numeric_limits<double>::infinity();
      const core::Vec2 e = core::Vec2(h.x() / h.z(), h.y() / h.z()) - r.xn;
      c += e.squaredNorm();
      if (JtJ) {
        Eigen::Matrix<double, 2, 3> dn_dh;
        dn_dh << 1.0 / h.z(), 0.0, -h.x() / (h.z() * h.z()), 0.0, 1.0 / h.z(),
            -h.y() / (h.z() * h.z());
        Eigen::Matrix3d dh_dx;
        dh_dx.col(0) = r.R_AtoC.col(0);
        dh_dx.col(1) = r.R_AtoC.col(1);
        dh_dx.col(2) = r.p_AinC;
        const Eigen::Matrix<double, 2, 3> Jr = dn_dh * dh_dx;
        *JtJ += Jr.transpose() * Jr;
        *Jtr += Jr.transpose() * e;
      }
    }
    return c;
  };
  double lambda = 1e-3;
  Eigen::Matrix3d JtJ;
  Vec3 Jtr;
  double c = cost(x, &JtJ, &Jtr);
  for (int it = 0; it < opt_.max_iterations && std::isfinite(c); ++it) {
    Eigen::Matrix3d Hm = JtJ;
    Hm.diagonal() *= (1.0 + lambda);
    const Vec3 dx = Hm.ldlt().solve(-Jtr);
    const Vec3 xn = x + dx;
    Eigen::Matrix3d JtJn;
    Vec3 Jtrn;
    const double cn = cost(xn, &JtJn, &Jtrn);
    if (cn < c) {
      x = xn;
      JtJ = JtJn;
      Jtr = Jtrn;
      const bool done = c - cn < 1e-12 * c || dx.norm() < 1e-10 * x.norm();
      c = cn;
      lambda = std::max(lambda / 10.0, 1e-10);
      if (done) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) break;
    }
  }
  if (!(x.z() > 0.0)) return TriangulationResult::kBadDepth;
  const Vec3 p_FinA = Vec3(x.x(), x.y(), 1.0) / x.z();
  const Vec3 pG = T_AtoG * p_FinA;

  for (const Ray& r : rays) {
    core::Vec2 uv;
    double depth = 0.0;
    if (!projectFeature(*r.T_ItoG, *r.cam, pG, &uv, nullptr, &depth) ||
        depth < opt_.min_depth || depth > opt_.max_depth)
      return TriangulationResult::kBadDepth;
    if ((uv - r.uv).norm() > opt_.max_reproj_px) return TriangulationResult::kLargeReprojection;
  }
  *p_FinG = pG;
  return TriangulationResult::kOk;
}

}  // namespace esvio::msckf
