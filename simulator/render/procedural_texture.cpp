#include "simulator/render/procedural_texture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace esvio::render {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Paints either in grey or with a mild random tint; always into a BGR canvas.
class Painter {
 public:
  Painter(int size, std::uint64_t seed, bool colour)
      : rng(seed), colour_(colour), img(size, size, CV_8UC3, cv::Scalar::all(128)) {}

  cv::Scalar tone(double lo, double hi) {
    const double g = rng.uniform(lo, hi);
    if (!colour_) return cv::Scalar::all(g);
    std::array<double, 3> c{};
    for (double& x : c) x = std::clamp(g * rng.uniform(0.6, 1.4), 0.0, 255.0);
    return {c[0], c[1], c[2]};
  }

  /// Adds value noise summed over octaves: cells^2 grid at the coarsest, doubling each octave.
  void noise(int cells, int octaves, double amplitude) {
    cv::Mat acc(img.size(), CV_32FC1, cv::Scalar(0.0f));
    double amp = amplitude;
    for (int o = 0; o < octaves; ++o, cells *= 2, amp *= 0.5) {
      cv::Mat grid(cells + 1, cells + 1, CV_32FC1);
      for (int y = 0; y < grid.rows; ++y)
        for (int x = 0; x < grid.cols; ++x)
          grid.at<float>(y, x) = static_cast<float>(rng.uniform(-amp, amp));
      cv::Mat up;
      cv::resize(grid, up, img.size(), 0, 0, cv::INTER_CUBIC);
      acc += up;
    }
    cv::Mat acc3;
    cv::cvtColor(acc, acc3, cv::COLOR_GRAY2BGR);
    cv::Mat f;
    img.convertTo(f, CV_32FC3);
    f += acc3;
    f.convertTo(img, CV_8UC3);  // saturating
  }

  void speckle(int count, double lo, double hi, int max_r) {
    for (int i = 0; i < count; ++i)
      cv::circle(img, point(), rng.integer(1, max_r), tone(lo, hi), cv::FILLED, cv::LINE_AA);
  }

  cv::Point point() { return {rng.integer(0, img.cols - 1), rng.integer(0, img.rows - 1)}; }

  void rectangles(int count, double scale, double lo, double hi) {
    const int n = img.cols;
    for (int i = 0; i < count; ++i) {
      const int w = std::max(2, static_cast<int>(n * scale * rng.uniform(0.4, 1.6)));
      const int h = std::max(2, static_cast<int>(n * scale * rng.uniform(0.4, 1.6)));
      const cv::Point p0 = point();
      const cv::Rect r(p0.x - w / 2, p0.y - h / 2, w, h);
      const bool frame = rng.uniform() < 0.3;
      const int thick = frame ? std::max(1, static_cast<int>(std::min(w, h) * rng.uniform(0.05, 0.2))) : cv::FILLED;
      cv::rectangle(img, r, tone(lo, hi), thick, cv::LINE_8);
    }
  }

  void checkerPatch(const cv::Rect& r, int cell, const cv::Scalar& a, const cv::Scalar& b) {
    for (int y = r.y; y < r.y + r.height; y += cell)
      for (int x = r.x; x < r.x + r.width; x += cell) {
        const bool odd = (((x - r.x) / cell) + ((y - r.y) / cell)) % 2;
        cv::rectangle(img, cv::Rect(x, y, std::min(cell, r.x + r.width - x), std::min(cell, r.y + r.height - y)),
                      odd ? a : b, cv::FILLED);
      }
  }

  void textLine(cv::Point org, double scale, int thickness, const cv::Scalar& ink, int max_x) {
    static const std::array<int, 6> kFonts = {cv::FONT_HERSHEY_SIMPLEX, cv::FONT_HERSHEY_PLAIN,
                                             cv::FONT_HERSHEY_DUPLEX,  cv::FONT_HERSHEY_COMPLEX,
                                             cv::FONT_HERSHEY_TRIPLEX, cv::FONT_HERSHEY_SCRIPT_SIMPLEX};
    const int font = kFonts[static_cast<size_t>(rng.integer(0, 5))];
    while (org.x < max_x) {
      std::string word;
      const int len = rng.integer(2, 9);
      for (int i = 0; i < len; ++i) {
        const int r = rng.integer(0, 35);
        word += static_cast<char>(r < 26 ? 'A' + r : '0' + (r - 26));
        if (rng.uniform() < 0.6) word.back() = static_cast<char>(std::tolower(word.back()));
      }
      int base = 0;
      const cv::Size sz = cv::getTextSize(word, font, scale, thickness, &base);
      if (org.x + sz.width > max_x) break;
      cv::putText(img, word, org, font, scale, ink, thickness, cv::LINE_AA);
      org.x += sz.width + static_cast<int>(sz.height * rng.uniform(0.4, 1.0));
    }
  }

  SplitMix64 rng;

 private:
  bool colour_;

 public:
  cv::Mat img;
};

void rectanglesStyle(Painter& p) {
  p.img.setTo(p.tone(90, 170));
  p.noise(4, 3, 30);
  const int n = p.img.cols;
  for (double s = 0.25; s * n >= 4; s *= 0.5)
    p.rectangles(static_cast<int>(std::lround(3.0 / s)), s, 20, 235);
}

void checkerStyle(Painter& p) {
  p.img.setTo(p.tone(110, 160));
  p.noise(4, 2, 16);
  p.noise(32, 1, 3);  // faint roughness: no 32 x 32 block is perfectly flat
  const int n = p.img.cols;
  // A dozen checker patches (cells of at least n/64) on a plain background: calibration boards
  // and chequered signs, not a wall covered in them.
  for (int i = 0; i < 10; ++i) {
    const int w = static_cast<int>(n * p.rng.uniform(0.12, 0.3));
    const int h = static_cast<int>(n * p.rng.uniform(0.12, 0.3));
    const cv::Point c = p.point();
    const cv::Rect r = cv::Rect(c.x - w / 2, c.y - h / 2, w, h) & cv::Rect(0, 0, n, n);
    if (r.area() == 0) continue;
    const int cell = std::max(n / 48, static_cast<int>(std::min(w, h) / p.rng.uniform(2.5, 5.0)));
    p.checkerPatch(r, cell, p.tone(60, 100), p.tone(160, 210));
  }
  for (int i = 0; i < 12; ++i)
    cv::circle(p.img, p.point(), static_cast<int>(n * p.rng.uniform(0.015, 0.05)), p.tone(50, 210),
               cv::FILLED, cv::LINE_AA);
}

void textStyle(Painter& p) {
  const int n = p.img.cols;
  p.img.setTo(p.tone(200, 245));
  p.noise(8, 4, 12);
  // Faint ruling: the page background has a few edges too (a graph-paper grid of n/32 would
  // make most of a poster's events).
  const cv::Scalar rule = p.tone(175, 200);
  for (int x = n / 8; x < n; x += n / 8) cv::line(p.img, {x, 0}, {x, n}, rule, 1);
  for (int y = n / 8; y < n; y += n / 8) cv::line(p.img, {0, y}, {n, y}, rule, 1);
  const int margin = n / 16;
  int y = margin;
  // A heading, then body text, with boxed "figures" (checker or rectangle blocks).
  while (y < n - margin) {
    const double r = p.rng.uniform();
    if (r < 0.2) {
      const double scale = n / 512.0 * p.rng.uniform(1.4, 2.4);
      y += static_cast<int>(30 * scale);
      p.textLine({margin, y}, scale, std::max(2, static_cast<int>(2 * scale)), p.tone(40, 100), n - margin);
      y += static_cast<int>(12 * scale);
    } else if (r < 0.3) {
      const int h = static_cast<int>(n * p.rng.uniform(0.08, 0.2));
      const int x0 = margin + p.rng.integer(0, n / 3);
      const cv::Rect box(x0, y, std::min(n - margin - x0, static_cast<int>(n * p.rng.uniform(0.25, 0.6))), h);
      if (p.rng.uniform() < 0.3)
        p.checkerPatch(box, std::max(n / 64, h / p.rng.integer(2, 4)), p.tone(50, 90), p.tone(170, 230));
      else {
        cv::rectangle(p.img, box, p.tone(90, 200), cv::FILLED);
        for (int k = 0; k < 5; ++k) {
          const cv::Point a(box.x + p.rng.integer(0, box.width), box.y + p.rng.integer(0, box.height));
          cv::rectangle(p.img, cv::Rect(a, cv::Size(p.rng.integer(3, box.width / 3 + 3), p.rng.integer(3, box.height / 2 + 3))) & box,
                        p.tone(60, 230), cv::FILLED);
        }
      }
      cv::rectangle(p.img, box, cv::Scalar::all(60), 2);
      y += h + n / 40;
    } else {
      // Body text: one line, then white space (line spacing of 1.5-3 x the text height).
      const double scale = n / 512.0 * p.rng.uniform(0.6, 1.0);
      y += static_cast<int>(26 * scale * p.rng.uniform(1.5, 3.0)) + 2;
      p.textLine({margin, y}, scale, std::max(1, static_cast<int>(std::lround(1.5 * scale))), p.tone(50, 110), n - margin);
    }
  }
}

void tilesStyle(Painter& p) {
  const int n = p.img.cols;
  const int tiles = p.rng.integer(5, 7);
  const int t = n / tiles;
  p.img.setTo(p.tone(95, 115));  // grout
  for (int i = 0; i < tiles; ++i)
    for (int j = 0; j < tiles; ++j) {
      const int g = std::max(2, t / 24);
      cv::rectangle(p.img, cv::Rect(i * t + g, j * t + g, t - 2 * g, t - 2 * g), p.tone(135, 185), cv::FILLED);
      if (p.rng.uniform() < 0.25)  // inlaid motif
        cv::rectangle(p.img, cv::Rect(i * t + t / 4, j * t + t / 4, t / 2, t / 2), p.tone(80, 210), p.rng.uniform() < 0.5 ? cv::FILLED : std::max(2, t / 20));
    }
  p.noise(16, 2, 8);
  // A few stains and chips, not a speckle over every tile.
  p.speckle(n * n / 4000, 70, 200, std::max(2, n / 128));
}

void planksStyle(Painter& p) {
  const int n = p.img.cols;
  int y = 0;
  while (y < n) {
    const int h = static_cast<int>(n * p.rng.uniform(0.08, 0.16));
    const cv::Scalar base = p.tone(90, 190);
    int x = -p.rng.integer(0, n / 2);
    while (x < n) {  // staggered board ends
      const int len = static_cast<int>(n * p.rng.uniform(0.3, 0.8));
      const cv::Rect r = cv::Rect(x, y, len, h) & cv::Rect(0, 0, n, n);
      cv::Scalar b = base;
      for (int c = 0; c < 3; ++c) b[c] = std::clamp(b[c] + p.rng.uniform(-25, 25), 0.0, 255.0);
      cv::rectangle(p.img, r, b, cv::FILLED);
      for (int s = 0; s < h / 6; ++s) {  // grain streaks, a shade off the board
        const int yy = y + p.rng.integer(0, h - 1);
        const int x0 = x + p.rng.integer(0, len / 2);
        cv::Scalar g = b;
        const double shade = p.rng.uniform(0.6, 1.3);
        for (int c = 0; c < 3; ++c) g[c] = std::clamp(g[c] * shade, 0.0, 255.0);
        cv::line(p.img, {x0, yy}, {x0 + p.rng.integer(len / 8, len / 2), yy + p.rng.integer(-2, 2)},
                 g, 1, cv::LINE_AA);
      }
      if (p.rng.uniform() < 0.4)
        cv::ellipse(p.img, {x + p.rng.integer(0, len), y + h / 2}, {p.rng.integer(3, h / 2 + 3), p.rng.integer(2, h / 3 + 2)}, 0, 0, 360,
                    p.tone(30, 90), 2, cv::LINE_AA);
      cv::line(p.img, {x, y}, {x, y + h}, cv::Scalar::all(25), 2);
      x += len;
    }
    cv::line(p.img, {0, y}, {n, y}, cv::Scalar::all(25), 2);
    y += h;
  }
  p.noise(32, 1, 8);
}

void facadeStyle(Painter& p) {
  const int n = p.img.cols;
  p.img.setTo(p.tone(120, 200));
  p.noise(8, 2, 20);
  const int storeys = 2, cols = p.rng.integer(2, 4);
  const int sh = n / storeys, cw = n / cols;
  for (int s = 0; s < storeys; ++s) {
    cv::rectangle(p.img, cv::Rect(0, s * sh + sh - sh / 14, n, sh / 14), p.tone(60, 120), cv::FILLED);  // ledge
    for (int c = 0; c < cols; ++c) {
      const int mx = cw / 6, my = sh / 5;
      const cv::Rect win(c * cw + mx, s * sh + my, cw - 2 * mx, sh - 2 * my - sh / 14);
      cv::rectangle(p.img, win, p.tone(225, 250), cv::FILLED);  // frame
      const int f = std::max(2, win.width / 14);
      const cv::Rect glass(win.x + f, win.y + f, win.width - 2 * f, win.height - 2 * f);
      const bool lit = p.rng.uniform() < 0.3;
      cv::rectangle(p.img, glass, lit ? p.tone(150, 230) : p.tone(15, 70), cv::FILLED);
      if (p.rng.uniform() < 0.5) {  // blinds
        for (int yy = glass.y; yy < glass.y + glass.height * p.rng.uniform(0.2, 0.9); yy += std::max(3, glass.height / 16))
          cv::line(p.img, {glass.x, yy}, {glass.x + glass.width, yy}, p.tone(120, 220), 1);
      }
      cv::line(p.img, {glass.x + glass.width / 2, glass.y}, {glass.x + glass.width / 2, glass.y + glass.height}, p.tone(225, 250), f);
      cv::line(p.img, {glass.x, glass.y + glass.height / 3}, {glass.x + glass.width, glass.y + glass.height / 3}, p.tone(225, 250), f);
    }
  }
  for (int i = 0; i < 3; ++i) {  // signs with text
    const cv::Rect sign(p.rng.integer(0, n * 2 / 3), p.rng.integer(0, n - n / 10), n / 3, n / 14);
    cv::rectangle(p.img, sign, p.tone(0, 255), cv::FILLED);
    p.textLine({sign.x + 4, sign.y + sign.height * 3 / 4}, n / 512.0 * 0.7, 2, p.tone(0, 255), sign.x + sign.width);
  }
  cv::line(p.img, {n - n / 30, 0}, {n - n / 30, n}, p.tone(40, 100), std::max(2, n / 60));  // drain pipe
}

void asphaltStyle(Painter& p) {
  const int n = p.img.cols;
  p.img.setTo(p.tone(75, 100));
  // Fine grain of low contrast: real asphalt is a near-uniform grey at driving distances.
  p.noise(8, 3, 14);
  p.noise(64, 1, 4);
  p.speckle(n * n / 1500, 45, 135, std::max(1, n / 300));
  for (int i = 0; i < 6; ++i)  // repair patches
    cv::rectangle(p.img, cv::Rect(p.point(), cv::Size(p.rng.integer(n / 16, n / 4), p.rng.integer(n / 16, n / 5))),
                  p.tone(55, 115), cv::FILLED);
  for (int i = 0; i < 10; ++i) {  // cracks
    cv::Point a = p.point();
    for (int k = 0; k < 8; ++k) {
      const cv::Point b = a + cv::Point(p.rng.integer(-n / 12, n / 12), p.rng.integer(-n / 12, n / 12));
      cv::line(p.img, a, b, p.tone(35, 60), 1 + (p.rng.uniform() < 0.3), cv::LINE_AA);
      a = b;
    }
  }
  // Dashed lane marking along u at the middle of the tile (the road mesh maps u along the road).
  const int y = n / 2, w = std::max(3, n / 40);
  for (int x = 0; x < n; x += n / 2)
    cv::rectangle(p.img, cv::Rect(x + n / 16, y - w / 2, n / 4, w), cv::Scalar::all(235), cv::FILLED);
  for (int x = 0; x < n; x += n / 8)  // kerb stones along the far edge
    cv::rectangle(p.img, cv::Rect(x, 0, n / 8 - 2, n / 24), p.tone(140, 210), cv::FILLED);
}

void skyStyle(Painter& p) {
  const int n = p.img.cols;
  p.img.setTo(p.tone(170, 200));
  p.noise(3, 5, 55);
  for (int i = 0; i < 4; ++i) {
    const cv::Point a = p.point();
    const double ang = p.rng.uniform(0, kPi);
    const cv::Point b = a + cv::Point(static_cast<int>(n * std::cos(ang)), static_cast<int>(n * std::sin(ang)));
    cv::line(p.img, a, b, p.tone(215, 245), std::max(2, n / 100), cv::LINE_AA);
  }
  for (int i = 0; i < 12; ++i)  // birds / distant specks
    cv::circle(p.img, p.point(), std::max(1, n / 256), p.tone(40, 90), cv::FILLED);
}

// A painted office wall: most of the area is plain paint with soft shading; a few large boards and
// frames, notes pinned in groups, light switches, a cable run and some round marks give corners
// at 2-3 scales. Tones stay within a factor ~3 of each other (log contrast <= 1.1).
void panelsStyle(Painter& p) {
  const int n = p.img.cols;
  const cv::Scalar paint = p.tone(140, 180);
  p.img.setTo(paint);
  p.noise(3, 3, 14);
  for (int i = 0; i < 4; ++i) {  // boards and picture frames
    const int w = static_cast<int>(n * p.rng.uniform(0.2, 0.4));
    const int h = static_cast<int>(n * p.rng.uniform(0.15, 0.35));
    const cv::Rect r(p.rng.integer(0, n - w), p.rng.integer(0, n - h), w, h);
    const bool frame = p.rng.uniform() < 0.5;
    cv::rectangle(p.img, r, p.tone(80, 215), frame ? std::max(3, n / 64) : cv::FILLED);
    if (!frame) cv::rectangle(p.img, r, p.tone(60, 110), std::max(2, n / 128));
  }
  for (int g = 0; g < 9; ++g) {  // groups of notes / labels
    const cv::Point c = p.point();
    for (int k = p.rng.integer(2, 5); k > 0; --k) {
      const int w = static_cast<int>(n * p.rng.uniform(0.03, 0.08));
      const int h = static_cast<int>(n * p.rng.uniform(0.03, 0.08));
      const cv::Point o = c + cv::Point(p.rng.integer(-n / 12, n / 12), p.rng.integer(-n / 12, n / 12));
      cv::rectangle(p.img, cv::Rect(o.x, o.y, w, h), p.tone(70, 230), cv::FILLED);
    }
  }
  for (int i = 0; i < 4; ++i) {  // switches / sockets: plate with a darker centre
    const cv::Point c = p.point();
    const int s = static_cast<int>(n * p.rng.uniform(0.025, 0.045));
    cv::rectangle(p.img, cv::Rect(c.x - s, c.y - s, 2 * s, 2 * s), p.tone(190, 230), cv::FILLED);
    cv::rectangle(p.img, cv::Rect(c.x - s / 3, c.y - s / 2, 2 * (s / 3) + 1, s), p.tone(80, 120), cv::FILLED);
  }
  {  // a cable run: one horizontal and one vertical segment
    const cv::Point a = p.point(), b(p.rng.integer(0, n - 1), a.y);
    const cv::Scalar c = p.tone(70, 110);
    cv::line(p.img, a, b, c, std::max(2, n / 128), cv::LINE_AA);
    cv::line(p.img, b, {b.x, p.rng.integer(0, n - 1)}, c, std::max(2, n / 128), cv::LINE_AA);
  }
  for (int i = 0; i < 10; ++i)
    cv::circle(p.img, p.point(), static_cast<int>(n * p.rng.uniform(0.01, 0.035)), p.tone(70, 220),
               cv::FILLED, cv::LINE_AA);
  p.noise(32, 1, 4);  // faint roughness over everything: no 32 x 32 block is perfectly flat
}

}  // namespace

bool parseTextureStyle(const std::string& name, TextureStyle* out) {
  static const std::pair<const char*, TextureStyle> kNames[] = {
      {"rectangles", TextureStyle::kRectangles}, {"checker", TextureStyle::kChecker},
      {"text", TextureStyle::kText},             {"tiles", TextureStyle::kTiles},
      {"planks", TextureStyle::kPlanks},         {"facade", TextureStyle::kFacade},
      {"asphalt", TextureStyle::kAsphalt},       {"sky", TextureStyle::kSky},
      {"panels", TextureStyle::kPanels}};
  for (const auto& [n, s] : kNames)
    if (name == n) {
      *out = s;
      return true;
    }
  return false;
}

std::string toString(TextureStyle s) {
  switch (s) {
    case TextureStyle::kRectangles: return "rectangles";
    case TextureStyle::kChecker: return "checker";
    case TextureStyle::kText: return "text";
    case TextureStyle::kTiles: return "tiles";
    case TextureStyle::kPlanks: return "planks";
    case TextureStyle::kFacade: return "facade";
    case TextureStyle::kAsphalt: return "asphalt";
    case TextureStyle::kSky: return "sky";
    case TextureStyle::kPanels: return "panels";
  }
  return "?";
}

cv::Mat makeTexture(TextureStyle style, int size, std::uint64_t seed, bool colour, double contrast) {
  if (!(contrast > 0.0 && contrast <= 1.0))
    throw std::invalid_argument("makeTexture: contrast must be in (0, 1]");
  Painter p(size, seed, colour);
  switch (style) {
    case TextureStyle::kRectangles: rectanglesStyle(p); break;
    case TextureStyle::kChecker: checkerStyle(p); break;
    case TextureStyle::kText: textStyle(p); break;
    case TextureStyle::kTiles: tilesStyle(p); break;
    case TextureStyle::kPlanks: planksStyle(p); break;
    case TextureStyle::kFacade: facadeStyle(p); break;
    case TextureStyle::kAsphalt: asphaltStyle(p); break;
    case TextureStyle::kSky: skyStyle(p); break;
    case TextureStyle::kPanels: panelsStyle(p); break;
  }
  if (contrast < 1.0) {
    // I' = m + contrast (I - m) around the mean grey m, on all channels alike (keeps the tint).
    const cv::Scalar mean = cv::mean(p.img);
    const double m = (mean[0] + mean[1] + mean[2]) / 3.0;
    p.img.convertTo(p.img, CV_8UC3, contrast, m * (1.0 - contrast));  // rounds and saturates
  }
  if (colour) return p.img;
  cv::Mat grey;
  cv::cvtColor(p.img, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

}  // namespace esvio::render
