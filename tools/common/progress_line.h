#pragma once
// A status line on stderr that a long-running tool rewrites in place ("\r"), rate-limited so that
// a fast loop does not spend its time printing.
#include <optional>
#include <string>

namespace esvio::tools {

class ProgressLine {
 public:
  /// The wall clock starts now; redraws are at least min_interval_s apart unless forced.
  explicit ProgressLine(double min_interval_s = 0.5);

  /// Whether to redraw now: the first call, every forced call, and otherwise once min_interval_s
  /// has passed since the last redraw. When due, returns the wall seconds since construction
  /// (what the line reports) and counts this as the last redraw; nullopt otherwise.
  std::optional<double> due(bool force = false);
  /// Rewrites the line with the printf-formatted text and flushes stderr.
  void draw(const char* format, ...) __attribute__((format(printf, 2, 3)));
  /// Ends a drawn line with "\n" (nothing if none was drawn since the last finish()).
  void finish();

  bool open() const { return open_; }
  /// Wall seconds since construction.
  double elapsed() const;

  /// Whether some ProgressLine left its line unfinished on stderr (an error message must then
  /// start on a new line; tools/common/cli.h does that).
  static bool anyOpen();

 private:
  double min_interval_, start_, last_ = -1.0;
  bool open_ = false;
};

/// "[#####.........]": `width` cells, the first round(fraction * width) filled (fraction clamped
/// to [0, 1], NaN taken as 0).
std::string progressBar(double fraction, int width = 30);
/// "HH:MM:SS" of a duration rounded to whole seconds (negative -> 00:00:00).
std::string clockTime(double seconds);

}  // namespace esvio::tools
