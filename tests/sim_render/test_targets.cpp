// Also: Renderer::draw / finish on two threads.
// One renderer drawing cameras of different sizes (the ground-truth feature tracker draws both
// cameras of a rig whose virtual images differ): each image equals that of a renderer that drew
// only that camera. The buffers now only grow; re-allocating them at every size change grew the
// process by ~5 MB per VGA render (tests/simulation/test_gt_features.cpp measures that).
#include <gtest/gtest.h>

#include <cstring>
#include <thread>
#include <vector>

#include "simulator/render/renderer.h"
#include "tests/sim_render/render_fixtures.h"

namespace esvio::render {
namespace {

using test::context;

// Bitwise (memcmp), so that +inf depth (no surface) and any NaN compare equal to themselves.
bool identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type() || !a.isContinuous() || !b.isContinuous())
    return false;
  return std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

TEST(RenderTargets, CamerasOfDifferentSizesShareOneRendererWithoutChangingTheirImages) {
  const Scene scene = Scene::load(esvio::test::sourceDir() / "scenes" / "office.yaml");
  const core::Pose T = scene.views.front().T_CtoW;
  // Small first, then larger in both sizes, then wider only and taller only (the buffers grow
  // in one dimension at a time), then smaller again, and a distorted camera (virtual image).
  const std::vector<core::CameraModel> cams = {
      test::pinhole(160, 120, 125.0, 79.5, 59.5), test::pinhole(320, 240, 250.0, 159.5, 119.5),
      test::pinhole(400, 100, 200.0, 199.5, 49.5), test::pinhole(100, 400, 200.0, 49.5, 199.5),
      test::davis240()};
  for (int k : {1, 2}) {
    RendererOptions opt;
    opt.supersampling = k;
    std::vector<RenderResult> own;
    for (const auto& cam : cams) own.push_back(Renderer(context(), scene, opt).render(T, cam));
    Renderer shared(context(), scene, opt);
    for (int round = 0; round < 2; ++round)
      for (size_t c = 0; c < cams.size(); ++c) {
        const RenderResult r = shared.render(T, cams[c]);
        EXPECT_TRUE(identical(r.intensity, own[c].intensity)) << "k " << k << " camera " << c;
        EXPECT_TRUE(identical(r.depth, own[c].depth)) << "k " << k << " camera " << c;
      }
  }
}

// Renderer::draw on this thread and Renderer::finish on another while the next view is drawn, as
// the simulator does: the images equal render()'s bit for bit (pinhole and distorted, with and
// without the half-pixel image), and finish refuses an empty Drawn.
TEST(RenderTargets, FinishingOnAnotherThreadWhileDrawingGivesRendersImages) {
  const Scene scene = Scene::load(esvio::test::sourceDir() / "scenes" / "office.yaml");
  const std::vector<core::CameraModel> cams = {test::pinhole(160, 120, 125.0, 79.5, 59.5),
                                               test::davis240()};
  for (const bool half : {false, true}) {
    RendererOptions opt;
    opt.half_pixel_intensity = half;
    Renderer r(context(), scene, opt);
    for (const auto& cam : cams) {
      std::vector<RenderResult> direct;
      std::vector<core::Pose> poses;
      for (const auto& v : scene.views) poses.push_back(v.T_CtoW);
      for (const auto& T : poses) direct.push_back(r.render(T, cam));
      std::vector<RenderResult> split(poses.size());
      Renderer::Drawn d = r.draw(poses[0], cam);
      for (size_t i = 0; i < poses.size(); ++i) {
        std::thread finisher(
            [&, i, drawn = std::move(d)]() mutable { split[i] = r.finish(std::move(drawn)); });
        if (i + 1 < poses.size()) d = r.draw(poses[i + 1], cam);
        finisher.join();
      }
      for (size_t i = 0; i < poses.size(); ++i) {
        EXPECT_TRUE(identical(split[i].intensity, direct[i].intensity)) << i;
        EXPECT_TRUE(identical(split[i].depth, direct[i].depth)) << i;
        EXPECT_EQ(split[i].intensity_half.empty(), direct[i].intensity_half.empty());
        if (!direct[i].intensity_half.empty()) {
          EXPECT_TRUE(identical(split[i].intensity_half, direct[i].intensity_half)) << i;
        }
      }
      EXPECT_GT(cv::countNonZero(direct[0].intensity), 0);
    }
  }
  Renderer r(context(), scene, RendererOptions{}), other(context(), scene, RendererOptions{});
  EXPECT_THROW(r.finish(Renderer::Drawn{}), std::invalid_argument);
  EXPECT_THROW(other.finish(r.draw(scene.views.front().T_CtoW, cams[1])), std::invalid_argument);
}

}  // namespace
}  // namespace esvio::render
