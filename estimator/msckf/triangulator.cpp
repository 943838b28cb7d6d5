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

void WindowCameras::build(const State& s) {
  clones_.clear();
  clones_.reserve(s.clones.size());
  for (int c = 0; c < 2; ++c) R_CtoI[c] = s.cam[c].T_CtoI.R();
  for (const auto& [t, cl] : s.clones) {
    CloneFrames f;
    f.t = t;
    f.clone = &cl;
    f.R_ItoG = cl.T_ItoG.R();
    f.R_ItoG_fej = cl.T_ItoG_fej.R();
    for (int c = 0; c < 2; ++c) {
      f.view[c].T_CtoG = cl.T_ItoG * s.cam[c].T_CtoI;
      f.view[c].T_GtoC = f.view[c].T_CtoG.inverse();
    }
    clones_.push_back(f);
  }
}

const WindowCameras::CloneFrames* WindowCameras::find(double t) const {
  auto it = std::lower_bound(clones_.begin(), clones_.end(), t,
                             [](const CloneFrames& f, double x) { return f.t < x; });
  return it != clones_.end() && it->t == t ? &*it : nullptr;
}

namespace {
struct Ray {
  Mat3 R_AtoC;
  Vec3 p_AinC;
  core::Vec2 xn;
  Vec3 bearing_G;
  const CameraState* cam;
  const WindowCameras::CloneFrames* frames;
  int c;
  core::Vec2 uv;
};

// Normalised-plane reprojection cost of the inverse-depth point x = (alpha, beta, rho) in the
// anchor frame A, and optionally its Gauss-Newton normal equations (J^T J, J^T e).
template <bool kJacobians>
double rayCost(const std::vector<Ray>& rays, const Vec3& xx, Eigen::Matrix3d* JtJ, Vec3* Jtr) {
  double c = 0.0;
  if constexpr (kJacobians) {
    JtJ->setZero();
    Jtr->setZero();
  }
  for (const Ray& r : rays) {
    const Vec3 h = r.R_AtoC * Vec3(xx.x(), xx.y(), 1.0) + xx.z() * r.p_AinC;
    if (!(h.z() > 1e-9)) return std::numeric_limits<double>::infinity();
    const core::Vec2 e = core::Vec2(h.x() / h.z(), h.y() / h.z()) - r.xn;
    c += e.squaredNorm();
    if constexpr (kJacobians) {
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
}
}  // namespace

TriangulationResult Triangulator::triangulate(const State& s, const FeatureTrack& f,
                                              Vec3* p_FinG) const {
  return triangulate(s, WindowCameras(s), f, p_FinG);
}

TriangulationResult Triangulator::triangulate(const State& s, const WindowCameras& wc,
                                              const FeatureTrack& f, Vec3* p_FinG) const {
  // Reused across calls (one per thread): the hot loop of an update does not allocate.
  thread_local std::vector<Ray> rays;
  rays.clear();
  Pose T_AtoG;
  bool have_anchor = false;
  for (const auto& [t, so] : f.obs) {
    const WindowCameras::CloneFrames* fr = wc.find(t);
    if (!fr) continue;
    for (int c = 0; c < 2; ++c) {
      if (!so.has[c]) continue;
      const CameraState& cam = s.cam[c];
      core::Vec2 xn;
      if (!cam.model.undistort(so.uv[c], &xn)) return TriangulationResult::kUndistortFailed;
      const Pose& T_CtoG = fr->view[c].T_CtoG;
      if (!have_anchor) {
        T_AtoG = T_CtoG;
        have_anchor = true;
      }
      const Pose T_AtoC = fr->view[c].T_GtoC * T_AtoG;
      rays.push_back(Ray{T_AtoC.R(), T_AtoC.p, xn, T_CtoG.q * Vec3(xn.x(), xn.y(), 1.0).normalized(),
                         &cam, fr, c, so.uv[c]});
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

  // Inverse-depth refinement in A (Levenberg-Marquardt with a simple damping schedule). A trial
  // point is first costed without Jacobians: they are needed only once it is accepted and the
  // iteration goes on (rejected trials and the final one skip them; the cost is the same number
  // either way, so the iterates do not change).
  Vec3 x(X.x() / X.z(), X.y() / X.z(), 1.0 / X.z());
  double lambda = 1e-3;
  Eigen::Matrix3d JtJ;
  Vec3 Jtr;
  double c = rayCost<true>(rays, x, &JtJ, &Jtr);
  for (int it = 0; it < opt_.max_iterations && std::isfinite(c); ++it) {
    Eigen::Matrix3d Hm = JtJ;
    Hm.diagonal() *= (1.0 + lambda);
    const Vec3 dx = Hm.ldlt().solve(-Jtr);
    const Vec3 xn = x + dx;
    const double cn = rayCost<false>(rays, xn, nullptr, nullptr);
    if (cn < c) {
      const bool done = c - cn < 1e-12 * c || dx.norm() < 1e-10 * xn.norm();
      x = xn;
      c = cn;
      lambda = std::max(lambda / 10.0, 1e-10);
      if (done || it + 1 == opt_.max_iterations) break;
      rayCost<true>(rays, x, &JtJ, &Jtr);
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
    if (!projectFeature(r.frames->R_ItoG, r.frames->clone->T_ItoG.p, wc.R_CtoI[r.c], *r.cam, pG,
                        &uv, nullptr, &depth) ||
        depth < opt_.min_depth || depth > opt_.max_depth)
      return TriangulationResult::kBadDepth;
    if ((uv - r.uv).norm() > opt_.max_reproj_px) return TriangulationResult::kLargeReprojection;
  }
  *p_FinG = pG;
  return TriangulationResult::kOk;
}

}  // namespace esvio::msckf
