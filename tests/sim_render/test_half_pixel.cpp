// RendererOptions::half_pixel_intensity: the half-pixel image is what a pixel centred at every
// half output pixel sees (the motion-compensated event synthesis warps it), and the output image
// is its even positions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "simulator/render/renderer.h"
#include "tests/sim_render/render_fixtures.h"

namespace esvio::render {
namespace {

using test::context;

RendererOptions withHalf(int k) {
  RendererOptions o;
  o.supersampling = k;
  o.half_pixel_intensity = true;
  return o;
}

// The camera moved by half a pixel along x: its pixel (x, y) looks along the ray of pixel
// (x + 0.5, y) of `cam` (the principal point is applied after the distortion).
core::CameraModel shiftedHalfPixel(const core::CameraModel& cam) {
  core::Vec4 F = cam.intrinsics();
  F[2] -= 0.5;
  return core::CameraModel(cam.width(), cam.height(), F, cam.model(), cam.distortion());
}

struct Diff {
  double mean = 0.0, p90 = 0.0;
};
// |a(y, x) - b(y, x)| over the pixels both images cover (non-zero), mean and 90th percentile.
Diff diff(const cv::Mat& a, const cv::Mat& b) {
  std::vector<double> d;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
      if (a.at<float>(y, x) > 0.0f && b.at<float>(y, x) > 0.0f)
        d.push_back(std::abs(a.at<float>(y, x) - b.at<float>(y, x)));
  Diff r;
  if (d.empty()) return r;
  for (double v : d) r.mean += v / d.size();
  std::nth_element(d.begin(), d.begin() + d.size() * 9 / 10, d.end());
  r.p90 = d[d.size() * 9 / 10];
  return r;
}

// Columns 1, 3, 5, ... of the half-pixel image's even rows: pixels shifted by half a pixel in x.
cv::Mat oddColumns(const cv::Mat& half) {
  cv::Mat out(half.rows / 2 + 1, half.cols / 2, CV_32FC1);
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) out.at<float>(y, x) = half.at<float>(2 * y, 2 * x + 1);
  return out;
}

class HalfPixel : public ::testing::TestWithParam<bool> {};  // distorted camera?

TEST_P(HalfPixel, ImageMatchesACameraShiftedByHalfAPixelAndItsEvenPositionsAreTheImage) {
  const Scene scene = Scene::load(esvio::test::sourceDir() / "scenes" / "office.yaml");
  const core::Pose T = scene.views.front().T_CtoW;
  const core::CameraModel cam =
      GetParam() ? test::davis240() : test::pinhole(240, 180, 180.0, 119.5, 89.5);
  for (int k : {2, 4}) {
    Renderer half(context(), scene, withHalf(k));
    const RenderResult r = half.render(T, cam);
    ASSERT_EQ(r.intensity_half.cols, 2 * cam.width() - 1);
    ASSERT_EQ(r.intensity_half.rows, 2 * cam.height() - 1);
    for (int y = 0; y < cam.height(); ++y)
      for (int x = 0; x < cam.width(); ++x)
        ASSERT_EQ(r.intensity.at<float>(y, x), r.intensity_half.at<float>(2 * y, 2 * x));
    // Without half pixels (same resampling) the image is the same up to the summation order.
    RendererOptions plain_opt;
    plain_opt.supersampling = k;
    Renderer plain(context(), scene, plain_opt);
    const RenderResult p = plain.render(T, cam);
    EXPECT_LT(diff(p.intensity, r.intensity).p90, 1e-6) << "k " << k;
    // A camera half a pixel to the right sees what the odd columns hold. The pinhole's k x k
    // samples are the same samples one (k/2) step over. The distorted camera's virtual image has
    // another sample grid: equal up to resampling.
    const RenderResult s = plain.render(T, shiftedHalfPixel(cam));
    const cv::Mat odd = oddColumns(r.intensity_half);
    const cv::Mat s_crop = s.intensity(cv::Rect(0, 0, odd.cols, odd.rows));
    const cv::Mat unshifted = p.intensity(cv::Rect(0, 0, odd.cols, odd.rows));
    const Diff to_shifted = diff(odd, s_crop), to_unshifted = diff(unshifted, s_crop);
    std::printf(
        "k %d distorted %d: odd columns vs shifted camera mean %.2e p90 %.2e; unshifted vs "
        "shifted mean %.2e\n",
        k, GetParam() ? 1 : 0, to_shifted.mean, to_shifted.p90, to_unshifted.mean);
    // Measured: pinhole 0.003 (k 2: the texture's level of detail comes from 2 x 2 sample
    // quads, which the shift regroups) and 5e-5 (k 4); radtan 0.21 and 0.17. A zero shift
    // scores 1, a shift the wrong way about 2.
    EXPECT_LT(to_shifted.mean, (GetParam() ? 0.3 : 0.01) * to_unshifted.mean) << "k " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Cameras, HalfPixel, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "RadTan" : "Pinhole"; });

TEST(HalfPixel, OddSupersamplingGivesNoHalfPixelImage) {
  const Scene scene = Scene::load(esvio::test::sourceDir() / "scenes" / "office.yaml");
  for (int k : {1, 3}) {
    Renderer r(context(), scene, withHalf(k));
    EXPECT_TRUE(r.render(scene.views.front().T_CtoW, test::davis240()).intensity_half.empty());
  }
}

}  // namespace
}  // namespace esvio::render
