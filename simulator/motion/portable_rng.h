#pragma once
// Platform-independent random variates for the simulator's motion module. std::mt19937_64's
// sequence is fixed by the standard, but std::uniform_real_distribution / normal_distribution are
// implementation-defined, so the variates are computed here: uniform from the top 53 bits,
// normal by the Box-Muller transform (both values of a pair are used, in a fixed order).
// Remaining platform dependence: std::log / sin / cos come from the C math library; glibc's are
// correctly rounded in practice, another libm could differ in the last bit of a variate.
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace esvio::sim {

class PortableRng {
 public:
  explicit PortableRng(std::uint64_t seed) : engine_(seed) {}

  /// SplitMix64 finaliser: decorrelated sub-seeds from one user seed (stream = 1, 2, ...).
  static std::uint64_t mixSeed(std::uint64_t seed, std::uint64_t stream) {
    std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// Standard normal.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();  // log(0) guard; probability 2^-53
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }
  /// +1 or -1 with equal probability.
  double sign() { return (engine_() >> 63) ? 1.0 : -1.0; }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace esvio::sim
