#pragma once
// Umeyama, "Least-squares estimation of transformation parameters between two point patterns",
// IEEE PAMI 13(4), 1991, eqs. (34)-(43): the similarity (or rigid transform) y ~ c R x + t that
// minimises sum |y_i - (c R x_i + t)|^2. The one implementation of the estimator: eval's
// trajectory alignment (evo's umeyama_alignment, numbers tested equal to evo) and the dynamic
// initialiser's 3-point pose hypotheses both call it.
#include <cstddef>

#include "estimator/core/so3.h"

namespace esvio::core {

/// y = scale * R * x + t.
struct Similarity {
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  double scale = 1.0;
};

enum class UmeyamaResult {
  kOk,
  kRankDeficient,  ///< fewer than 2 singular values of the cross-covariance above machine epsilon
                   ///< (evo's rank test: all points on one line, or one point)
  kZeroSpread,     ///< with_scale and the x points have zero variance
};

/// x[0..n), y[0..n) matched points, n >= 1. *out is written only on kOk.
UmeyamaResult umeyama(const Vec3* x, const Vec3* y, std::size_t n, bool with_scale,
                      Similarity* out);

}  // namespace esvio::core
