// Drawing the visible parts front to back (RendererOptions::DrawOrder::kFrontToBack) changes what
// llvmpipe shades, not what the image shows: on every view of the bundled scenes the images equal
// those drawn in the scene's order, except where two parts' surfaces meet exactly (a depth tie,
// which the part drawn first wins), and the parts are reordered.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "simulator/render/renderer.h"
#include "tests/sim_render/render_fixtures.h"

namespace esvio::render {
namespace {

int differing(const cv::Mat& a, const cv::Mat& b) {
  EXPECT_EQ(a.size(), b.size());
  EXPECT_EQ(a.type(), b.type());
  if (a.size() != b.size() || a.type() != b.type()) return -1;
  const cv::Mat flat_a = a.reshape(1), flat_b = b.reshape(1);
  cv::Mat ne;
  cv::compare(flat_a, flat_b, ne, cv::CMP_NE);
  return cv::countNonZero(ne);
}

TEST(RenderOrder, FrontToBackGivesTheSceneOrdersImagesExceptAtDepthTies) {
  const std::filesystem::path scenes = esvio::test::sourceDir() / "scenes";
  RendererOptions loaded, sorted;
  loaded.draw_order = RendererOptions::DrawOrder::kAsLoaded;
  sorted.draw_order = RendererOptions::DrawOrder::kFrontToBack;
  loaded.half_pixel_intensity = sorted.half_pixel_intensity = true;
  const core::CameraModel cams[2] = {test::pinhole(640, 480, 320.0, 319.5, 239.5),
                                     test::davis240()};
  int total_differing = 0;
  // The lounge (third-party furniture standing on the floor and against the walls: more
  // surfaces that meet) when its meshes were extracted (tools/install_deps.sh).
  std::vector<std::string> names = {"office", "desk", "street"};
  if (std::filesystem::exists(scenes / "thirdparty" / ".complete")) names.push_back("lounge");
  for (const std::string& name : names) {
    const Scene scene = Scene::load(scenes / (name + ".yaml"));
    Renderer r_loaded(test::context(), scene, loaded), r_sorted(test::context(), scene, sorted);
    int moved = 0;
    for (const SceneView& v : scene.views)
      for (const core::CameraModel& cam : cams) {
        const RenderResult a = r_loaded.render(v.T_CtoW, cam);
        const RenderResult b = r_sorted.render(v.T_CtoW, cam);
        EXPECT_EQ(r_loaded.lastStats().parts_moved, 0);
        EXPECT_EQ(r_loaded.lastStats().parts_drawn, r_sorted.lastStats().parts_drawn);
        moved += r_sorted.lastStats().parts_moved;
        const double n = static_cast<double>(a.intensity.total());
        const int d_int = differing(a.intensity, b.intensity);
        const int d_half = differing(a.intensity_half, b.intensity_half);
        const int d_depth = differing(a.depth, b.depth);
        // Measured 2026-12-25: 0 differing pixels in 23 of the 24 views (the lounge's six
        // included), 3 of 307200 (intensity; 14 half pixels, 2 depths) in the street's "drive"
        // at VGA.
        const std::string where = name + " " + v.name + " " +
                                  std::to_string(cam.width()) + "x" + std::to_string(cam.height());
        EXPECT_LE(d_int, 1e-4 * n) << where;
        EXPECT_LE(d_half, 4e-4 * n) << where;
        EXPECT_LE(d_depth, 1e-4 * n) << where;
        total_differing += d_int;
      }
    EXPECT_GT(moved, 0) << name;
  }
  EXPECT_LE(total_differing, 20);
}

}  // namespace
}  // namespace esvio::render
