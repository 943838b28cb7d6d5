#include "estimator/eval/alignment.h"

#include <cmath>
#include <stdexcept>

#include "estimator/core/umeyama.h"

namespace esvio::eval {

using core::Mat3;
using core::Vec3;

AlignMethod parseAlignMethod(const std::string& name) {
  if (name == "none") return AlignMethod::kNone;
  if (name == "se3") return AlignMethod::kSe3;
  if (name == "sim3") return AlignMethod::kSim3;
  if (name == "posyaw") return AlignMethod::kPosYaw;
  throw std::invalid_argument("unknown alignment '" + name + "' (expected se3|sim3|posyaw|none)");
}

std::string toString(AlignMethod method) {
  switch (method) {
    case AlignMethod::kNone:
      return "none";
    case AlignMethod::kSe3:
      return "se3";
    case AlignMethod::kSim3:
      return "sim3";
    case AlignMethod::kPosYaw:
      return "posyaw";
  }
  return "?";
}

core::Pose Alignment::apply(const core::Pose& T_ItoE) const {
  return core::Pose(Mat3(R_EtoG * T_ItoE.R()), apply(T_ItoE.p));
}

namespace {

void checkSizes(const std::vector<Vec3>& p_E, const std::vector<Vec3>& p_G) {
  if (p_E.size() != p_G.size()) throw std::invalid_argument("alignment: point sets differ in size");
  if (p_E.empty()) throw std::invalid_argument("alignment: no points");
}

Vec3 mean(const std::vector<Vec3>& p) {
  Vec3 m = Vec3::Zero();
  for (const Vec3& x : p) m += x;
  return m / static_cast<double>(p.size());
}

}  // namespace

Alignment alignUmeyama(const std::vector<Vec3>& p_E, const std::vector<Vec3>& p_G,
                       bool with_scale) {
  checkSizes(p_E, p_G);
  // x = estimate, y = ground truth, as evo's umeyama_alignment.
  core::Similarity sim;
  switch (core::umeyama(p_E.data(), p_G.data(), p_E.size(), with_scale, &sim)) {
    case core::UmeyamaResult::kOk:
      break;
    case core::UmeyamaResult::kRankDeficient:
      throw std::runtime_error(
          "degenerate trajectory for alignment (cross-covariance rank < 2: points on a line or "
          "a single point)");
    case core::UmeyamaResult::kZeroSpread:
      throw std::runtime_error("degenerate estimate: zero spread for sim3");
  }
  Alignment a;
  a.R_EtoG = sim.R;
  a.p_EinG = sim.t;
  a.scale = sim.scale;
  return a;
}

Alignment alignPosYaw(const std::vector<Vec3>& p_E, const std::vector<Vec3>& p_G) {
  checkSizes(p_E, p_G);
  const Vec3 mu_E = mean(p_E);
  const Vec3 mu_G = mean(p_G);
  // Minimising sum |g_i - Rz e_i|^2 over the yaw of Rz = [c -s 0; s c 0; 0 0 1] (centred points)
  // is maximising sum g_i^T Rz e_i = tr(Rz H), H = sum e_i g_i^T, and
  // tr(Rz H) = c (H00 + H11) + s (H01 - H10)  ->  yaw = atan2(H01 - H10, H00 + H11).
  Mat3 H = Mat3::Zero();
  for (std::size_t i = 0; i < p_E.size(); ++i)
    H.noalias() += (p_E[i] - mu_E) * (p_G[i] - mu_G).transpose();
  const double yaw = std::atan2(H(0, 1) - H(1, 0), H(0, 0) + H(1, 1));
  Alignment a;
  a.R_EtoG = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
  a.p_EinG = mu_G - a.R_EtoG * mu_E;
  return a;
}

Alignment align(AlignMethod method, const std::vector<Vec3>& p_E, const std::vector<Vec3>& p_G) {
  switch (method) {
    case AlignMethod::kNone:
      checkSizes(p_E, p_G);
      return Alignment{};
    case AlignMethod::kSe3:
      return alignUmeyama(p_E, p_G, false);
    case AlignMethod::kSim3:
      return alignUmeyama(p_E, p_G, true);
    case AlignMethod::kPosYaw:
      return alignPosYaw(p_E, p_G);
  }
  throw std::invalid_argument("alignment: bad method");
}

}  // namespace esvio::eval
