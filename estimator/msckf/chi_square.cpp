#include "estimator/msckf/chi_square.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace esvio::msckf {

namespace {

// Regularised lower incomplete gamma P(a, x).
double gammaP(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_pre = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    // P = e^{-x} x^a / Gamma(a+1) * sum_n x^n / ((a+1)...(a+n))
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-16) break;
    }
    return std::exp(log_pre) * sum;
  }
  // Q = e^{-x} x^a / Gamma(a) * 1 / (x + 1 - a - 1(1-a)/(x + 3 - a - ...)), modified Lentz.
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(log_pre) * h;
}

}  // namespace

double chiSquareCdf(double x, int dof) { return gammaP(0.5 * dof, 0.5 * x); }

double chiSquareQuantile(double p, int dof) {
  if (!(p > 0.0 && p < 1.0) || dof < 1) return std::numeric_limits<double>::quiet_NaN();
  const double k = dof;
  // Wilson-Hilferty start: (chi2/k)^(1/3) ~ N(1 - 2/(9k), 2/(9k)).
  // Normal quantile by bisection on erfc (cheap, only for the start value).
  double lo_z = -10.0, hi_z = 10.0;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo_z + hi_z);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo_z : hi_z) = mid;
  }
  const double z = 0.5 * (lo_z + hi_z);
  const double s = 2.0 / (9.0 * k);
  double x = k * std::pow(std::max(1.0 - s + z * std::sqrt(s), 1e-3), 3.0);
  // Bracket, then Newton with bisection fallback; pdf = x^{k/2-1} e^{-x/2} / (2^{k/2} Gamma(k/2)).
  double lo = 0.0, hi = std::max(2.0 * x, k + 20.0 * std::sqrt(2.0 * k) + 50.0);
  while (chiSquareCdf(hi, dof) < p) hi *= 2.0;
  for (int i = 0; i < 200; ++i) {
    const double f = chiSquareCdf(x, dof) - p;
    if (f < 0.0) lo = x; else hi = x;
    const double logpdf =
        (0.5 * k - 1.0) * std::log(x) - 0.5 * x - 0.5 * k * std::log(2.0) - std::lgamma(0.5 * k);
    double xn = x - f / std::exp(logpdf);
    if (!(xn > lo && xn < hi)) xn = 0.5 * (lo + hi);
    if (std::abs(xn - x) <= 1e-13 * std::max(1.0, x)) return xn;
    x = xn;
  }
  return x;
}

ChiSquareTable::ChiSquareTable(double p, int max_dof) : p_(p) {
  q_.resize(std::max(max_dof, 0) + 1, 0.0);
  for (int d = 1; d <= max_dof; ++d) q_[d] = chiSquareQuantile(p, d);
}

double ChiSquareTable::operator()(int dof) const {
  if (dof >= 1 && dof < static_cast<int>(q_.size())) return q_[dof];
  return chiSquareQuantile(p_, dof);
}

}  // namespace esvio::msckf
