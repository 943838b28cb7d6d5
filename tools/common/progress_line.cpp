#include "tools/common/progress_line.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace esvio::tools {

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
// stderr is one per process, so is the question whether a line on it is unfinished.
bool g_line_open = false;
}  // namespace

ProgressLine::ProgressLine(double min_interval_s) : min_interval_(min_interval_s), start_(now()) {}

std::optional<double> ProgressLine::due(bool force) {
  const double wall = now() - start_;
  if (!force && wall - last_ < min_interval_) return std::nullopt;
  last_ = wall;
  return wall;
}

void ProgressLine::draw(const char* format, ...) {
  std::fputc('\r', stderr);
  va_list args;
  va_start(args, format);
  std::vfprintf(stderr, format, args);
  va_end(args);
  std::fflush(stderr);
  open_ = g_line_open = true;
}

void ProgressLine::finish() {
  if (!open_) return;
  std::fputc('\n', stderr);
  open_ = g_line_open = false;
}

double ProgressLine::elapsed() const { return now() - start_; }

bool ProgressLine::anyOpen() { return g_line_open; }

std::string progressBar(double fraction, int width) {
  const double f = fraction > 0.0 ? std::min(fraction, 1.0) : 0.0;  // also NaN -> 0
  const int fill = static_cast<int>(std::round(f * width));
  // append() rather than "[" + std::string: GCC 12 warns falsely (-Wrestrict, PR 105329) on that.
  std::string bar = "[";
  bar.append(static_cast<std::size_t>(fill), '#');
  bar.append(static_cast<std::size_t>(width - fill), '.');
  return bar.append("]");
}

std::string clockTime(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

}  // namespace esvio::tools
