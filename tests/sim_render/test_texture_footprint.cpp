// RendererOptions::texture_footprint_px: textures filtered for a fixed image-space footprint at
// any supersampling k, so that raising k refines the geometric edges and no longer adds texture
// detail. The images must then converge in k; where the bias is 0 (k = 1 at the default 0.75 px,
// k <= 2 at 0.5 px) they stay those of the former rule bit for bit.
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

TEST(TextureFootprint, ImagesConvergeInTheSupersamplingAndStayWhereUnbiased) {
  const Scene scene = Scene::load(esvio::test::sourceDir() / "scenes" / "desk.yaml");
  const core::CameraModel cam = test::davis240();
  auto options = [](int k, double footprint) {
    RendererOptions o;
    o.supersampling = k;
    o.texture_footprint_px = footprint;
    return o;
  };
  EXPECT_NE(options(2, -1.0).validate().find("texture_footprint_px"), std::string::npos);
  const double fp = RendererOptions{}.texture_footprint_px;
  double before = 0.0, after = 0.0;
  // No bias (log2(k footprint) <= 0, clamped to 0): the images of the former rule.
  Renderer a1(test::context(), scene, options(1, 0.0)), b1(test::context(), scene, options(1, fp));
  Renderer a2(test::context(), scene, options(2, 0.0)), b2(test::context(), scene, options(2, 0.5));
  // The default at k = 2 (bias log2(1.5) > 0) and at k = 3: the images must change.
  Renderer c2(test::context(), scene, options(2, fp));
  Renderer a3(test::context(), scene, options(3, 0.0)), b3(test::context(), scene, options(3, fp));
  Renderer former4(test::context(), scene, options(4, 0.0)),
      former8(test::context(), scene, options(8, 0.0));
  Renderer new4(test::context(), scene, options(4, fp)),
      new8(test::context(), scene, options(8, fp));
  auto differing = [&](Renderer& a, Renderer& b, const SceneView& v) {
    cv::Mat ne;
    cv::compare(a.render(v.T_CtoW, cam).intensity, b.render(v.T_CtoW, cam).intensity, ne,
                cv::CMP_NE);
    return cv::countNonZero(ne);
  };
  const int n_px = cam.width() * cam.height();
  for (const SceneView& v : scene.views) {
    EXPECT_EQ(differing(a1, b1, v), 0) << v.name;
    EXPECT_EQ(differing(a2, b2, v), 0) << v.name;
    EXPECT_GT(differing(a2, c2, v), n_px / 10) << v.name;
    EXPECT_GT(differing(a3, b3, v), n_px / 10) << v.name;
    // k = 4 against k = 8, the former rule and the footprint rule.
    const double n = static_cast<double>(scene.views.size());
    before += meanLogDifference(former4.render(v.T_CtoW, cam).intensity,
                                former8.render(v.T_CtoW, cam).intensity) /
              n;
    after += meanLogDifference(new4.render(v.T_CtoW, cam).intensity,
                               new8.render(v.T_CtoW, cam).intensity) /
             n;
  }
  std::printf("mean |log I(k=4) - log I(k=8)|: former rule %.5f, footprint %.2f px %.5f\n", before,
              fp, after);
  // Measured 2026-12-25 (desk, its three views, DAVIS240 radtan): 0.00316 with the former rule,
  // 0.00112 with a 0.5 px footprint, 0.00102 with 0.75 px (the default); it must at least halve the
  // difference.
  EXPECT_LT(after, 0.5 * before);
}

}  // namespace
}  // namespace esvio::render
