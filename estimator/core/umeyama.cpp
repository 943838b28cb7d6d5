#include "estimator/core/umeyama.h"

#include <Eigen/SVD>
#include <limits>

namespace esvio::core {

UmeyamaResult umeyama(const Vec3* x, const Vec3* y, std::size_t n_points, bool with_scale,
                      Similarity* out) {
  const double n = static_cast<double>(n_points);
  // Eqs. (34)-(35): means; (36): variance of the source points; (38): covariance
  // Sigma_xy = 1/n sum (y - mu_y)(x - mu_x)^T.
  Vec3 mu_x = Vec3::Zero(), mu_y = Vec3::Zero();
  for (std::size_t i = 0; i < n_points; ++i) mu_x += x[i];
  for (std::size_t i = 0; i < n_points; ++i) mu_y += y[i];
  mu_x /= n;
  mu_y /= n;
  double sigma2_x = 0.0;
  Mat3 Sigma = Mat3::Zero();
  for (std::size_t i = 0; i < n_points; ++i) {
    const Vec3 dx = x[i] - mu_x;
    sigma2_x += dx.squaredNorm();
    Sigma.noalias() += (y[i] - mu_y) * dx.transpose();
  }
  sigma2_x /= n;
  Sigma /= n;

  // SVD Sigma = U D V^T (text between eqs. 38 and 39). Rank m-1 = 2 is enough for a unique
  // rotation; below that the problem is degenerate.
  Eigen::JacobiSVD<Mat3> svd(Sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 d = svd.singularValues();
  int rank = 0;
  for (int k = 0; k < 3; ++k)
    if (d(k) > std::numeric_limits<double>::epsilon()) ++rank;
  if (rank < 2) return UmeyamaResult::kRankDeficient;

  // Eq. (43): S = diag(1, 1, -1) when det(U) det(V) < 0, which makes R a proper rotation (the
  // reflection case of Kabsch/Umeyama); eq. (40): R = U S V^T.
  const Mat3& U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  Vec3 S = Vec3::Ones();
  if (U.determinant() * V.determinant() < 0.0) S(2) = -1.0;

  Similarity a;
  a.R = U * S.asDiagonal() * V.transpose();
  if (with_scale) {
    if (!(sigma2_x > 0.0)) return UmeyamaResult::kZeroSpread;
    a.scale = d.dot(S) / sigma2_x;  // eq. (42): c = tr(D S) / sigma_x^2
  }
  a.t = mu_y - a.scale * (a.R * mu_x);  // eq. (41)
  *out = a;
  return UmeyamaResult::kOk;
}

}  // namespace esvio::core
