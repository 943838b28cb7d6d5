#pragma once
// gt_features.csv of a simulated dataset (esvio_sim --gt-features, simulator/sim/gt_features.h):
// a header "t,id,cam,u,v,u_true,v_true", then one observation per line:
//   t       IMU clock [s] (the trajectory's time: the simulator renders at T_ItoW(t))
//   id      track id, shared by both cameras
//   cam     0 left, 1 right
//   u, v    observed raw (distorted) pixel [px], with the simulated pixel noise
//   u_true, v_true  the same without noise [px] (read, not used by the estimator)
// Lines of one frame share t; frames come in increasing t. The reader streams one frame at a
// time; the writer writes every number in the shortest form that reads back to the identical
// double (text_parse.h), so write -> read is bit-exact.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/core/camera.h"
#include "estimator/io/text_parse.h"

namespace esvio::io {

struct GtFeatureObservation {
  uint64_t id = 0;
  int cam = 0;                              ///< 0 left, 1 right
  core::Vec2 uv = core::Vec2::Zero();       ///< observed pixel (with noise), raw distorted
  core::Vec2 uv_true = core::Vec2::Zero();  ///< the same without noise
};

struct GtFeatureFrame {
  double t_imu = 0.0;  ///< IMU clock (the trajectory's), as in the file
  std::vector<GtFeatureObservation> obs;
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

  LineReader reader_;
  std::vector<std::string_view> fields_;
  bool have_line_ = false;  // line_* hold a parsed line not yet returned
  bool have_prev_ = false;
  double prev_t_ = 0.0;
  double line_t_ = 0.0;
  GtFeatureObservation line_obs_;
};

/// Writes the frames atomically (temp + rename, text_parse.h), so that reading the file gives
/// them back bit-identically; a frame without observations leaves no line (the reader never
/// returns an empty frame). Throws std::invalid_argument for what the reader would refuse or
/// read differently: a non-finite number, cam not 0 or 1, an id above 2^63 - 1, frame times not
/// strictly increasing (two frames at one t would read as one), the same (id, cam) twice in a
/// frame; std::runtime_error on I/O.
void writeGtFeaturesCsv(const std::string& path, const std::vector<GtFeatureFrame>& frames);

}  // namespace esvio::io
