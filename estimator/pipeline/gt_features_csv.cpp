#include "estimator/pipeline/gt_features_csv.h"

#include <set>
#include <utility>

#include "estimator/io/input_error.h"

namespace esvio::pipeline {

namespace {
const std::vector<const char*> kColumns = {"t", "id", "cam", "u", "v", "u_true", "v_true"};
}  // namespace

GtFeatureCsvReader::GtFeatureCsvReader(const std::string& path) : reader_(path) {
  std::string_view line;
  if (!reader_.next(&line)) throw io::InputError(path, "", "empty file (expected a header)");
  io::splitFields(line, ',', &fields_);
  bool ok = fields_.size() == kColumns.size();
  for (std::size_t i = 0; ok && i < kColumns.size(); ++i) {
    std::string_view f = fields_[i];
    if (i == 0 && !f.empty() && f.front() == '#') f = io::trim(f.substr(1));
    ok = f == kColumns[i];
  }
  if (!ok) reader_.fail("expected the header 't,id,cam,u,v,u_true,v_true'");
}

bool GtFeatureCsvReader::readLine() {
  std::string_view line;
  do {
    if (!reader_.next(&line)) return false;
  } while (io::isBlankOrComment(line));
  io::splitFields(line, ',', &fields_);
  io::expectFieldCount(reader_, fields_, kColumns);
  const double t = io::fieldDouble(reader_, fields_, 0, "t");
  const int64_t id = io::fieldInt(reader_, fields_, 1, "id");
  const int64_t cam = io::fieldInt(reader_, fields_, 2, "cam");
  if (id < 0) reader_.fail("column 2 (id) must be >= 0, got " + std::to_string(id));
  if (cam != 0 && cam != 1) reader_.fail("column 3 (cam) must be 0 or 1, got " + std::to_string(cam));
  const double u = io::fieldDouble(reader_, fields_, 3, "u");
  const double v = io::fieldDouble(reader_, fields_, 4, "v");
  const double ut = io::fieldDouble(reader_, fields_, 5, "u_true");
  const double vt = io::fieldDouble(reader_, fields_, 6, "v_true");
  if (have_prev_ && t < prev_t_)
    reader_.fail("t " + io::formatDouble(t) + " is before the previous line's " +
                 io::formatDouble(prev_t_) + " (lines must be in time order)");
  have_prev_ = true;
  prev_t_ = t;
  line_t_ = t;
  line_obs_.id = static_cast<uint64_t>(id);
  line_obs_.cam = static_cast<int>(cam);
  line_obs_.uv = core::Vec2(u, v);
  line_obs_.t = t;
  line_true_ = core::Vec2(ut, vt);
  have_line_ = true;
  return true;
}

bool GtFeatureCsvReader::peekTime(double* t_imu) {
  if (!have_line_ && !readLine()) return false;
  *t_imu = line_t_;
  return true;
}

bool GtFeatureCsvReader::next(GtFeatureFrame* frame) {
  frame->obs.clear();
  frame->uv_true.clear();
  if (!have_line_ && !readLine()) return false;
  frame->t_imu = line_t_;
  std::set<std::pair<uint64_t, int>> seen;
  while (have_line_ && line_t_ == frame->t_imu) {
    if (!seen.emplace(line_obs_.id, line_obs_.cam).second)
      reader_.fail("id " + std::to_string(line_obs_.id) + " cam " + std::to_string(line_obs_.cam) +
                   " appears twice at t " + io::formatDouble(line_t_));
    frame->obs.push_back(line_obs_);
    frame->uv_true.push_back(line_true_);
    have_line_ = false;
    if (!readLine()) break;
  }
  return true;
}

}  // namespace esvio::pipeline
