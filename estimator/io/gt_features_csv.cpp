#include "estimator/io/gt_features_csv.h"

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>

#include "estimator/io/input_error.h"

namespace esvio::io {

namespace {
const std::vector<const char*> kColumns = {"t", "id", "cam", "u", "v", "u_true", "v_true"};
}  // namespace

GtFeatureCsvReader::GtFeatureCsvReader(const std::string& path) : reader_(path) {
  std::string_view line;
  if (!reader_.next(&line)) throw InputError(path, "", "empty file (expected a header)");
  splitFields(line, ',', &fields_);
  bool ok = fields_.size() == kColumns.size();
  for (std::size_t i = 0; ok && i < kColumns.size(); ++i) {
    std::string_view f = fields_[i];
    if (i == 0 && !f.empty() && f.front() == '#') f = trim(f.substr(1));
    ok = f == kColumns[i];
  }
  if (!ok) reader_.fail("expected the header 't,id,cam,u,v,u_true,v_true'");
}

bool GtFeatureCsvReader::readLine() {
  std::string_view line;
  do {
    if (!reader_.next(&line)) return false;
  } while (isBlankOrComment(line));
  splitFields(line, ',', &fields_);
  expectFieldCount(reader_, fields_, kColumns);
  const double t = fieldDouble(reader_, fields_, 0, "t");
  const int64_t id = fieldInt(reader_, fields_, 1, "id");
  const int64_t cam = fieldInt(reader_, fields_, 2, "cam");
  if (id < 0) reader_.fail("column 2 (id) must be >= 0, got " + std::to_string(id));
  if (cam != 0 && cam != 1)
    reader_.fail("column 3 (cam) must be 0 or 1, got " + std::to_string(cam));
  const double u = fieldDouble(reader_, fields_, 3, "u");
  const double v = fieldDouble(reader_, fields_, 4, "v");
  const double ut = fieldDouble(reader_, fields_, 5, "u_true");
  const double vt = fieldDouble(reader_, fields_, 6, "v_true");
  if (have_prev_ && t < prev_t_)
    reader_.fail("t " + formatDouble(t) + " is before the previous line's " +
                 formatDouble(prev_t_) + " (lines must be in time order)");
  have_prev_ = true;
  prev_t_ = t;
  line_t_ = t;
  line_obs_.id = static_cast<uint64_t>(id);
  line_obs_.cam = static_cast<int>(cam);
  line_obs_.uv = core::Vec2(u, v);
  line_obs_.uv_true = core::Vec2(ut, vt);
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
  if (!have_line_ && !readLine()) return false;
  frame->t_imu = line_t_;
  std::set<std::pair<uint64_t, int>> seen;
  while (have_line_ && line_t_ == frame->t_imu) {
    if (!seen.emplace(line_obs_.id, line_obs_.cam).second)
      reader_.fail("id " + std::to_string(line_obs_.id) + " cam " + std::to_string(line_obs_.cam) +
                   " appears twice at t " + formatDouble(line_t_));
    frame->obs.push_back(line_obs_);
    have_line_ = false;
    if (!readLine()) break;
  }
  return true;
}

void writeGtFeaturesCsv(const std::string& path, const std::vector<GtFeatureFrame>& frames) {
  // Checked before the file is created: a refused write leaves nothing behind.
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const GtFeatureFrame& f = frames[k];
    auto fail = [&](const std::string& what) {
      throw std::invalid_argument(path + ": frame " + std::to_string(k) + " (t " +
                                  formatDouble(f.t_imu) + "): " + what);
    };
    if (!std::isfinite(f.t_imu)) fail("time is not finite");
    if (k > 0 && !(f.t_imu > frames[k - 1].t_imu)) fail("time not after the previous frame's");
    std::set<std::pair<uint64_t, int>> seen;
    for (const GtFeatureObservation& o : f.obs) {
      const auto obs = [&] {
        return "id " + std::to_string(o.id) + " cam " + std::to_string(o.cam);
      };
      if (o.cam != 0 && o.cam != 1) fail(obs() + ": cam must be 0 or 1");
      if (o.id > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()))
        fail(obs() + ": id above 2^63 - 1 (the reader's integer)");
      if (!o.uv.allFinite() || !o.uv_true.allFinite()) fail(obs() + ": pixel is not finite");
      if (!seen.emplace(o.id, o.cam).second) fail(obs() + ": appears twice");
    }
  }
  AtomicTextWriter w(path);
  w.write("t,id,cam,u,v,u_true,v_true\n");
  std::string line;
  for (const GtFeatureFrame& f : frames)
    for (const GtFeatureObservation& o : f.obs) {
      line.clear();
      appendDouble(&line, f.t_imu);
      line += ',';
      line += std::to_string(o.id);
      line += ',';
      line += o.cam == 0 ? '0' : '1';
      for (double x : {o.uv.x(), o.uv.y(), o.uv_true.x(), o.uv_true.y()}) {
        line += ',';
        appendDouble(&line, x);
      }
      line += '\n';
      w.write(line);
    }
  w.commit();
}

}  // namespace esvio::io
