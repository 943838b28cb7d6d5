#include "tools/esvio_eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace esvio::tools {

namespace {

// matplotlib's default colours (tab:blue for the estimate), BGR.
const cv::Scalar kGtColor(40, 40, 40);
const cv::Scalar kEstColor(180, 119, 31);
const cv::Scalar kGridColor(225, 225, 225);
const cv::Scalar kTextColor(20, 20, 20);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

/// 1, 2 or 5 times a power of ten, the smallest not below raw.
double niceStep(double raw) {
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= raw * (1.0 - 1e-9)) return m * decade;
  return 10.0 * decade;
}

std::string tickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < 0.5 * step * 1e-6 ? 0.0 : v);
  return buf;
}

void putTextCentered(cv::Mat& img, const std::string& s, cv::Point c, double scale, int thick,
                     const cv::Scalar& color) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFont, scale, thick, &base);
  cv::putText(img, s, cv::Point(c.x - sz.width / 2, c.y + sz.height / 2), kFont, scale, color,
              thick, cv::LINE_AA);
}

}  // namespace

std::string renderTopViewPng(const eval::EvalResult& r, const std::string& title_extra) {
  const int W = 1100, H = 900;
  const int left = 100, right = 40, top = 105, bottom = 80;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Rect area(left, top, W - left - right, H - top - bottom);

  // Data bounds over both curves, padded; then widen one axis so metres/pixel are equal.
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto grow = [&](const core::Vec3& p) {
    x0 = std::min(x0, p.x()); x1 = std::max(x1, p.x());
    y0 = std::min(y0, p.y()); y1 = std::max(y1, p.y());
  };
  for (const auto& T : r.gt) grow(T.p);
  for (const auto& T : r.est_aligned) grow(T.p);
  double span = std::max({x1 - x0, y1 - y0, 1e-3});
  const double pad = 0.05 * span;
  x0 -= pad; x1 += pad; y0 -= pad; y1 += pad;
  const double m_per_px = std::max((x1 - x0) / area.width, (y1 - y0) / area.height);
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  x0 = cx - 0.5 * m_per_px * area.width;  x1 = cx + 0.5 * m_per_px * area.width;
  y0 = cy - 0.5 * m_per_px * area.height; y1 = cy + 0.5 * m_per_px * area.height;
  // Sub-pixel drawing: OpenCV's `shift` gives 1/16 px resolution for smooth anti-aliased curves.
  constexpr int kShift = 4;
  constexpr double kSub = 1 << kShift;
  auto toPx = [&](double x, double y) {
    return cv::Point2d(area.x + (x - x0) / m_per_px, area.y + area.height - (y - y0) / m_per_px);
  };

  // Grid and tick labels, same step on both axes (equal aspect).
  const double step = niceStep(std::max(x1 - x0, y1 - y0) / 8.0);
  for (double x = std::ceil(x0 / step) * step; x <= x1; x += step) {
    const int px = static_cast<int>(std::lround(toPx(x, 0).x));
    cv::line(img, {px, area.y}, {px, area.y + area.height}, kGridColor, 1);
    cv::line(img, {px, area.y + area.height}, {px, area.y + area.height + 6}, kTextColor, 1);
    putTextCentered(img, tickLabel(x, step), {px, area.y + area.height + 22}, 0.5, 1, kTextColor);
  }
  for (double y = std::ceil(y0 / step) * step; y <= y1; y += step) {
    const int py = static_cast<int>(std::lround(toPx(0, y).y));
    cv::line(img, {area.x, py}, {area.x + area.width, py}, kGridColor, 1);
    cv::line(img, {area.x - 6, py}, {area.x, py}, kTextColor, 1);
    const std::string s = tickLabel(y, step);
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, 0.5, 1, &base);
    cv::putText(img, s, {area.x - 10 - sz.width, py + sz.height / 2}, kFont, 0.5, kTextColor, 1,
                cv::LINE_AA);
  }

  // Curves: the estimate, then the ground truth dashed on top (evo's style) so both stay visible
  // where they overlap; start (circle) and end (square) markers of the ground truth.
  std::vector<cv::Point2d> gt_px, est_px;
  for (const auto& T : r.gt) gt_px.push_back(toPx(T.p.x(), T.p.y()));
  for (const auto& T : r.est_aligned) est_px.push_back(toPx(T.p.x(), T.p.y()));
  auto sub = [&](const cv::Point2d& q) {
    return cv::Point(static_cast<int>(std::lround(q.x * kSub)), static_cast<int>(std::lround(q.y * kSub)));
  };
  {
    std::vector<cv::Point> pts;
    for (const auto& q : est_px) pts.push_back(sub(q));
    cv::polylines(img, pts, false, kEstColor, 3, cv::LINE_AA, kShift);
  }
  {
    // Dashes of 9 px drawn, 6 px skipped, measured along the curve in pixels.
    const double on = 9.0, period = 15.0;
    double phase = 0.0;
    for (std::size_t i = 1; i < gt_px.size(); ++i) {
      const cv::Point2d a = gt_px[i - 1], b = gt_px[i];
      const double len = cv::norm(b - a);
      double s0 = 0.0;
      while (s0 < len) {
        const double in_period = std::fmod(phase + s0, period);
        const double step = std::min(len - s0, in_period < on ? on - in_period : period - in_period);
        if (in_period < on) {
          const cv::Point2d p0 = a + (b - a) * (s0 / len), p1 = a + (b - a) * ((s0 + step) / len);
          cv::line(img, sub(p0), sub(p1), kGtColor, 2, cv::LINE_AA, kShift);
        }
        s0 += step;
      }
      phase = std::fmod(phase + len, period);
    }
  }
  if (!gt_px.empty()) {
    cv::circle(img, sub(gt_px.front()), 7 << kShift, cv::Scalar(60, 160, 60), 2, cv::LINE_AA, kShift);
    const cv::Point e(static_cast<int>(gt_px.back().x), static_cast<int>(gt_px.back().y));
    cv::rectangle(img, cv::Rect(e.x - 6, e.y - 6, 13, 13), cv::Scalar(40, 40, 200), 2, cv::LINE_AA);
  }
  cv::rectangle(img, area, kTextColor, 1);

  // Legend: one row between the title and the axes, so it never hides a curve.
  const std::string est_label = r.align_method == eval::AlignMethod::kNone
                                    ? "estimate (not aligned)"
                                    : "estimate (" + eval::toString(r.align_method) + "-aligned)";
  const std::string labels[3] = {"ground truth", est_label, "start / end"};
  int widths[3], total = 0;
  for (int i = 0; i < 3; ++i) {
    int base = 0;
    widths[i] = 50 + cv::getTextSize(labels[i], kFont, 0.55, 1, &base).width;
    total += widths[i] + (i < 2 ? 30 : 0);
  }
  int lx = W / 2 - total / 2;
  const int ly = top - 22;
  for (int i = 0; i < 3; ++i) {
    if (i == 0) {  // dashed, like the curve
      for (int k = 0; k < 3; ++k)
        cv::line(img, {lx + 15 * k, ly}, {lx + 15 * k + 9, ly}, kGtColor, 2, cv::LINE_AA);
    } else if (i == 1) {
      cv::line(img, {lx, ly}, {lx + 40, ly}, kEstColor, 3, cv::LINE_AA);
    } else {
      cv::circle(img, {lx + 10, ly}, 6, cv::Scalar(60, 160, 60), 2, cv::LINE_AA);
      cv::rectangle(img, cv::Rect(lx + 24, ly - 6, 13, 13), cv::Scalar(40, 40, 200), 2, cv::LINE_AA);
    }
    cv::putText(img, labels[i], {lx + 50, ly + 6}, kFont, 0.55, kTextColor, 1, cv::LINE_AA);
    lx += widths[i] + 30;
  }

  // Title, axis labels.
  char title[256];
  std::snprintf(title, sizeof title, "ATE %s: RMSE %.4f m, %.3f deg  (%zu poses, %.1f m path)",
                eval::toString(r.align_method).c_str(), r.ate.trans.rmse, r.ate.rot.rmse,
                r.ate.trans.count, r.gt_path_length_m);
  putTextCentered(img, title, {W / 2, 28}, 0.72, 2, kTextColor);
  if (!title_extra.empty()) putTextCentered(img, title_extra, {W / 2, 54}, 0.5, 1, cv::Scalar(90, 90, 90));
  putTextCentered(img, "x [m]", {area.x + area.width / 2, H - 28}, 0.62, 1, kTextColor);
  {
    // OpenCV draws horizontal text only: render "y [m]" into a strip and rotate it.
    cv::Mat strip(30, 120, CV_8UC3, cv::Scalar(255, 255, 255));
    putTextCentered(strip, "y [m]", {60, 15}, 0.62, 1, kTextColor);
    cv::Mat rotated;
    cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int y = area.y + area.height / 2 - rotated.rows / 2;
    rotated.copyTo(img(cv::Rect(12, y, rotated.cols, rotated.rows)));
  }

  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error("PNG encoding failed");
  return std::string(png.begin(), png.end());
}

}  // namespace esvio::tools
