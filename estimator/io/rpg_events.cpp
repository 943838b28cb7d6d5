#include "estimator/io/rpg_events.h"

#include <stdexcept>
#include <vector>

#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"

namespace esvio::io {
namespace {

const std::vector<const char*> kNames = {"t", "x", "y", "p"};
constexpr int kMaxSensorSide = 65535;  // pixel coordinates are uint16

// One "t x y p" line (already split) -> event, checking it against the sensor.
core::Event parseEvent(const LineReader& r, const std::vector<std::string_view>& f, int width,
                       int height) {
  expectFieldCount(r, f, kNames);
  const double t = fieldDouble(r, f, 0, "t");
  const int64_t x = fieldInt(r, f, 1, "x");
  const int64_t y = fieldInt(r, f, 2, "y");
  const int64_t p = fieldInt(r, f, 3, "p");
  if (t < 0.0) r.fail("column 1 (t) is negative: '" + std::string(f[0]) + "'");
  if (x < 0 || x >= width || y < 0 || y >= height) {
    r.fail("pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") outside the " +
           std::to_string(width) + "x" + std::to_string(height) + " sensor");
  }
  if (p != 0 && p != 1) r.fail("column 4 (p) must be 0 or 1, got '" + std::string(f[3]) + "'");
  return core::Event{t, static_cast<uint16_t>(x), static_cast<uint16_t>(y),
                     static_cast<int8_t>(p == 1 ? 1 : -1)};
}

}  // namespace

std::string RpgEventsOptions::validate() const {
  if (width < 0 || width > kMaxSensorSide) return "width: must be in [0, 65535]";
  if (height < 0 || height > kMaxSensorSide) return "height: must be in [0, 65535]";
  if ((width == 0) != (height == 0)) return "width: give both width and height, or neither";
  return "";
}

RpgEventReader::RpgEventReader(const std::string& path, const RpgEventsOptions& options)
    : reader_(std::make_unique<LineReader>(path)), width_(options.width), height_(options.height) {
  const std::string err = options.validate();
  if (!err.empty()) throw std::invalid_argument("RpgEventsOptions." + err);
  // The first non-blank line decides: two fields are the "width height" header, else an event.
  std::string_view line;
  std::vector<std::string_view> f;
  while (reader_->next(&line)) {
    if (isBlankOrComment(line)) continue;
    splitFields(line, ' ', &f);
    if (f.size() == 2) {
      const int64_t w = fieldInt(*reader_, f, 0, "width");
      const int64_t h = fieldInt(*reader_, f, 1, "height");
      const std::string size = std::to_string(w) + "x" + std::to_string(h);
      if (w <= 0 || h <= 0 || w > kMaxSensorSide || h > kMaxSensorSide)
        reader_->fail("sensor size " + size + " out of range [1, 65535]");
      if (width_ > 0 && (w != width_ || h != height_)) {
        reader_->fail("sensor size " + size + " differs from the given " +
                      std::to_string(width_) + "x" + std::to_string(height_));
      }
      width_ = static_cast<int>(w);
      height_ = static_cast<int>(h);
      return;
    }
    if (width_ == 0)
      reader_->fail("no 'width height' first line and no sensor size given in RpgEventsOptions");
    pending_ = parseEvent(*reader_, f, width_, height_);
    have_pending_ = have_prev_ = true;
    prev_t_ = pending_.t;
    return;
  }
  if (width_ == 0) throw InputError(path, "", "empty file and no sensor size given");
}

RpgEventReader::~RpgEventReader() = default;
RpgEventReader::RpgEventReader(RpgEventReader&&) noexcept = default;
RpgEventReader& RpgEventReader::operator=(RpgEventReader&&) noexcept = default;

const std::string& RpgEventReader::path() const { return reader_->path(); }

bool RpgEventReader::fill() {
  if (have_pending_) return true;
  std::string_view line;
  std::vector<std::string_view>& f = fields_;
  while (reader_->next(&line)) {
    if (isBlankOrComment(line)) continue;
    splitFields(line, ' ', &f);
    pending_ = parseEvent(*reader_, f, width_, height_);
    if (have_prev_ && pending_.t < prev_t_) {
      reader_->fail("t = " + std::string(f[0]) + " is before the previous event (" +
                    formatDouble(prev_t_) + " s)");
    }
    have_prev_ = have_pending_ = true;
    prev_t_ = pending_.t;
    return true;
  }
  return false;
}

std::size_t RpgEventReader::next(std::size_t max_events, core::EventArray* out) {
  out->clear();
  while (out->size() < max_events && fill()) {
    out->push_back(pending_);
    have_pending_ = false;
  }
  return out->size();
}

std::size_t RpgEventReader::nextUntil(double t_end, core::EventArray* out) {
  out->clear();
  while (fill() && pending_.t <= t_end) {
    out->push_back(pending_);
    have_pending_ = false;
  }
  return out->size();
}

}  // namespace esvio::io
