#include "estimator/pipeline/ground_truth_init.h"

#include <algorithm>
#include <stdexcept>

#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"

namespace esvio::pipeline {

std::vector<BiasSample> readImuBiasCsv(const std::string& path) {
  static const std::vector<const char*> cols = {"t", "bgx", "bgy", "bgz", "bax", "bay", "baz"};
  io::LineReader r(path);
  std::string_view line;
  std::vector<std::string_view> f;
  if (!r.next(&line)) throw io::InputError(path, "", "empty file (expected a header)");
  io::splitFields(line, ',', &f);
  bool ok = f.size() == cols.size();
  for (std::size_t i = 0; ok && i < cols.size(); ++i) ok = f[i] == cols[i];
  if (!ok) r.fail("expected the header 't,bgx,bgy,bgz,bax,bay,baz'");
  std::vector<BiasSample> out;
  while (r.next(&line)) {
    if (io::isBlankOrComment(line)) continue;
    io::splitFields(line, ',', &f);
    io::expectFieldCount(r, f, cols);
    BiasSample b;
    b.t = io::fieldDouble(r, f, 0, "t");
    for (int k = 0; k < 3; ++k) {
      b.bg[k] = io::fieldDouble(r, f, 1 + k, cols[1 + k]);
      b.ba[k] = io::fieldDouble(r, f, 4 + k, cols[4 + k]);
    }
    if (!out.empty() && b.t <= out.back().t) r.fail("t is not after the previous line's");
    out.push_back(b);
  }
  return out;
}

GroundTruthInitializer::GroundTruthInitializer(core::Trajectory T_ItoG,
                                               std::vector<BiasSample> biases,
                                               const GroundTruthInitOptions& options)
    : gt_(std::move(T_ItoG)), biases_(std::move(biases)), opt_(options) {
  if (const std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("GroundTruthInitOptions." + e);
}

bool GroundTruthInitializer::stateAt(double t, msckf::ImuState* x, msckf::Mat15* P0) const {
  core::Pose T;
  if (!core::interpolateAt(gt_, t, &T)) return false;
  // Central difference, shrunk to one side at the ends of the ground truth.
  const double h = opt_.velocity_half_window;
  const double ta = std::max(t - h, gt_.front().t), tb = std::min(t + h, gt_.back().t);
  core::Pose Ta, Tb;
  core::Vec3 v = core::Vec3::Zero();
  if (tb > ta && core::interpolateAt(gt_, ta, &Ta) && core::interpolateAt(gt_, tb, &Tb))
    v = (Tb.p - Ta.p) / (tb - ta);

  msckf::ImuState s;
  s.t = t;
  s.q_ItoG = T.q;
  s.p_IinG = T.p;
  s.v_IinG = v;
  if (!biases_.empty()) {
    // Last sample at or before t (the first one if t precedes them all).
    auto it = std::upper_bound(biases_.begin(), biases_.end(), t,
                               [](double tt, const BiasSample& b) { return tt < b.t; });
    const BiasSample& b = it == biases_.begin() ? *it : *(it - 1);
    s.bg = b.bg;
    s.ba = b.ba;
  }
  *x = s;
  P0->setZero();
  auto var = [](double sigma) { return sigma * sigma; };
  P0->diagonal().segment<3>(0).setConstant(var(opt_.sigma_theta));
  P0->diagonal().segment<3>(3).setConstant(var(opt_.sigma_position));
  P0->diagonal().segment<3>(6).setConstant(var(opt_.sigma_velocity));
  P0->diagonal().segment<3>(9).setConstant(var(opt_.sigma_bg));
  P0->diagonal().segment<3>(12).setConstant(var(opt_.sigma_ba));
  return true;
}

}  // namespace esvio::pipeline
