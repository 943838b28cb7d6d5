#pragma once
// Chi-square quantiles for the Mahalanobis gating of the MSCKF update, without Boost:
// the regularised lower incomplete gamma function P(k/2, x/2) (series for x < a + 1, Lentz's
// continued fraction otherwise) inverted by safeguarded Newton iterations started from the
// Wilson-Hilferty approximation. Accurate to 1e-13 relative (measured against 50-digit mpmath
// for dof 1..500 at p = 0.95 and 0.99; README: why not Boost.Math).
#include <vector>

namespace esvio::msckf {

/// CDF of the chi-square distribution with `dof` degrees of freedom at x.
double chiSquareCdf(double x, int dof);
/// x with chiSquareCdf(x, dof) = p, p in (0, 1), dof >= 1.
double chiSquareQuantile(double p, int dof);

/// Table of quantiles for dof = 1..max_dof, computed once at construction.
class ChiSquareTable {
 public:
  ChiSquareTable(double p = 0.95, int max_dof = 500);
  /// Quantile for dof (computed on the fly beyond the table).
  double operator()(int dof) const;
  double probability() const { return p_; }

 private:
  double p_;
  std::vector<double> q_;
};

}  // namespace esvio::msckf
