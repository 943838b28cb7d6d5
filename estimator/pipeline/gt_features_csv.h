#pragma once
// gt_features.csv of a simulated dataset (esvio_sim --gt-features, simulator/sim/gt_features.h):
// a header "t,id,cam,u,v,u_true,v_true", then one observation per line:
//   t       IMU clock [s] (the trajectory's time: the simulator renders at T_ItoW(t))
//   id      track id, shared by both cameras
//   cam     0 left, 1 right
//   u, v    observed raw (distorted) pixel, with the simulated pixel noise
//   u_true, v_true  the same without noise (read, not used by the estimator)
// Lines of one frame share t; frames come in increasing t. Streamed one frame at a time.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/io/text_parse.h"
#include "estimator/msckf/feature_database.h"

namespace esvio::pipeline {

struct GtFeatureFrame {
  double t_imu = 0.0;                           ///< IMU clock, as in the file
  std::vector<msckf::FeatureObservation> obs;   ///< obs[i].t = t_imu (callers convert)
  std::vector<core::Vec2> uv_true;              ///< noise-free pixels, same order as obs
};

/// Throws io::InputError "path:LINE: what" for: a missing file or header, a wrong column count,
/// non-numbers / NaN / inf, a negative or non-integer id, cam not 0 or 1, t decreasing from one
/// line to the next, the same (id, cam) twice in one frame. A last line without an end of line
/// is read (text_parse.h); one cut short has too few columns.
class GtFeatureCsvReader {
 public:
  explicit GtFeatureCsvReader(const std::string& path);

  /// The next frame (all lines with the next t); false at the end of the file.
  bool next(GtFeatureFrame* frame);
  /// Time (IMU clock) of the next frame without consuming it; false at the end of the file.
  bool peekTime(double* t_imu);

  const std::string& path() const { return reader_.path(); }
  std::size_t lineNumber() const { return reader_.lineNumber(); }

 private:
  bool readLine();  // parses the next data line into line_*; false at the end

  io::LineReader reader_;
  std::vector<std::string_view> fields_;
  bool have_line_ = false;  // line_* hold a parsed line not yet returned
  bool have_prev_ = false;
  double prev_t_ = 0.0;
  double line_t_ = 0.0;
  msckf::FeatureObservation line_obs_;
  core::Vec2 line_true_ = core::Vec2::Zero();
};

}  // namespace esvio::pipeline
