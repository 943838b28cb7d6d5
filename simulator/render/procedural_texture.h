#pragma once
// Seeded procedural textures for the bundled scenes: edges and corners at several scales (an
// event camera sees nothing on blank walls), but at the density and contrast of real indoor and
// street surfaces: an event camera's output rate is roughly (edge length in view) x (image speed)
// x (log contrast / C), so hard full-range edges every few texels give 10-50x the 1-10 M events/s
// of real sensors. Styles other than kRectangles keep most tones within a log contrast of ~1 and
// their finest structure at >= n/64. Deterministic across platforms: a splitmix64 stream
// (no std:: distributions, whose output is implementation-defined) and OpenCV drawing primitives.
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace esvio::render {

enum class TextureStyle {
  kRectangles,  ///< overlapping random rectangles and frames at 5 scales over multi-scale noise
                ///< (dense, full contrast: synthetic test rooms, not the bundled scenes)
  kChecker,     ///< checkerboard patches (cells >= n/64) on a plain background, plus discs
  kText,        ///< poster/page: lines of text-like strokes, headings, boxed figures
  kTiles,       ///< floor tiles with grout, per-tile tone and speckle
  kPlanks,      ///< wooden boards: seams, grain streaks, knots
  kFacade,      ///< building front: storeys of framed windows, signs, pipes
  kAsphalt,     ///< road: fine grain, patches, cracks, lane markings along u
  kSky,         ///< soft clouds with a few contrails (low contrast but not blank)
  kPanels,      ///< painted wall: a few large boards and frames, notes, switches, cables, discs
};

/// "rectangles", "checker", "text", "tiles", "planks", "facade", "asphalt", "sky", "panels";
/// false if unknown.
bool parseTextureStyle(const std::string& name, TextureStyle* out);
std::string toString(TextureStyle s);

/// size x size image, CV_8UC1 (grey) or CV_8UC3 (BGR, ready for cv::imwrite) when colour.
/// contrast in (0, 1] scales every pixel's deviation from the image mean grey (linear intensity):
/// an edge between tones a and b gives log(a/b) / C events per pixel it crosses, so 0.6 roughly
/// halves the events of the style's strongest edges and removes the faintest altogether.
cv::Mat makeTexture(TextureStyle style, int size, std::uint64_t seed, bool colour = false,
                    double contrast = 1.0);

/// splitmix64: tiny, fast, fully specified, good enough for texture layout.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  ///< [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  int integer(int lo, int hi) {  ///< [lo, hi]
    return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1));
  }

 private:
  std::uint64_t s_;
};

}  // namespace esvio::render
