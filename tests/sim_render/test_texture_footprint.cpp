// RendererOptions::texture_footprint_px: textures filtered for half an output pixel at any
// supersampling k, so that raising k refines the geometric edges and no longer adds texture
// detail. The images must then converge in k, and at k <= 2 (where the bias is 0) stay those of
// the former rule bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "simulator/render/renderer.h"
#include "tests/sim_render/render_fixtures.h"

namespace esvio::render {
namespace {

// Mean |log(eps + a) - log(eps + b)| over the pixels (eps as the event generator's default):
// what a contrast threshold sees.
double meanLogDifference(const cv::Mat& a, const cv::Mat& b) {
  double sum = 0.0;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
      sum += std::abs(std::log(0.02 + a.at<float>(y, x)) - std::log(0.02 + b.at<float>(y, x)));
  return sum / static_cast<double>(a.total());
}

TEST(TextureFootprint, ImagesConvergeInTheSupersamplingAndStayAtTwo) {
  const Scene scene = Scene::load(esvio::test::sourceDir() / "scenes" / "desk.yaml");
  const core::CameraModel cam = test::davis240();
  auto options = [](int k, double footprint) {
    RendererOptions o;
    o.supersampling = k;
    o.texture_footprint_px = footprint;
    return o;
  };
  EXPECT_NE(options(2, -1.0).validate().find("texture_footprint_px"), std::string::npos);
  double before = 0.0, after = 0.0;
  // k = 2: no bias, the same images (k = 1 has none either: log2(0.5) < 0, clamped to 0).
  Renderer a2(test::context(), scene, options(2, 0.0)), b2(test::context(), scene, options(2, 0.5));
  Renderer former4(test::context(), scene, options(4, 0.0)),
      former8(test::context(), scene, options(8, 0.0));
  Renderer new4(test::context(), scene, options(4, 0.5)),
      new8(test::context(), scene, options(8, 0.5));
  // k = 3: the bias is log2(1.5) > 0, so the images must change (the option is applied).
  Renderer a3(test::context(), scene, options(3, 0.0)), b3(test::context(), scene, options(3, 0.5));
  for (const SceneView& v : scene.views) {
    const RenderResult ra = a2.render(v.T_CtoW, cam), rb = b2.render(v.T_CtoW, cam);
    cv::Mat ne;
    cv::compare(ra.intensity, rb.intensity, ne, cv::CMP_NE);
    EXPECT_EQ(cv::countNonZero(ne), 0) << v.name;
    cv::compare(a3.render(v.T_CtoW, cam).intensity, b3.render(v.T_CtoW, cam).intensity, ne,
                cv::CMP_NE);
    EXPECT_GT(cv::countNonZero(ne), static_cast<int>(ra.intensity.total() / 10)) << v.name;
    // k = 4 against k = 8, the former rule and the footprint rule.
    const double n = static_cast<double>(scene.views.size());
    before += meanLogDifference(former4.render(v.T_CtoW, cam).intensity,
                                former8.render(v.T_CtoW, cam).intensity) /
              n;
    after += meanLogDifference(new4.render(v.T_CtoW, cam).intensity,
                               new8.render(v.T_CtoW, cam).intensity) /
             n;
  }
  std::printf("mean |log I(k=4) - log I(k=8)|: former rule %.5f, half-pixel footprint %.5f\n",
              before, after);
  // Measured 2026-12-25 (desk, its three views, DAVIS240 radtan): 0.00316 with the former rule,
  // 0.00112 with the footprint rule; it must at least halve the difference.
  EXPECT_LT(after, 0.5 * before);
}

}  // namespace
}  // namespace esvio::render
