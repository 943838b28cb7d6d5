// The bundled scenes load without warnings, render headless with (almost) no blank pixels and
// plenty of corners, and rendering is deterministic.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "simulator/render/clutter_scene.h"
#include "simulator/render/renderer.h"
#include "tests/sim_render/render_fixtures.h"

namespace esvio::render {
namespace {

using test::context;

struct ViewStats {
  double blank = 0.0;  ///< fraction of pixels with no surface
  int corners = 0;     ///< Shi-Tomasi corners (quality 0.01, 7 px apart, at most 2000)
};

ViewStats stats(const RenderResult& r) {
  ViewStats s;
  s.blank = 1.0 - static_cast<double>(cv::countNonZero(r.depth < std::numeric_limits<float>::infinity())) /
                      r.depth.total();
  cv::Mat u8;
  r.intensity.convertTo(u8, CV_8U, 255.0);
  std::vector<cv::Point2f> pts;
  cv::goodFeaturesToTrack(u8, pts, 2000, 0.01, 7);
  s.corners = static_cast<int>(pts.size());
  return s;
}

void savePreview(const std::filesystem::path& file, const RenderResult& r) {
  cv::Mat u8;
  r.intensity.convertTo(u8, CV_8U, 255.0);
  cv::imwrite(file.string(), u8);
}

class BundledScene : public ::testing::TestWithParam<std::string> {};

TEST_P(BundledScene, RendersEveryViewWithFewBlankPixelsAndManyCorners) {
  const auto dir = esvio::test::scratchDir();
  const Scene scene = Scene::load(esvio::test::sourceDir() / "scenes" / (GetParam() + ".yaml"));
  EXPECT_TRUE(scene.warnings.messages().empty());
  ASSERT_GE(scene.views.size(), 2u);
  Renderer r(context(), scene);
  const core::CameraModel vga = test::pinhole(640, 480, 320.0, 319.5, 239.5);
  for (const SceneView& v : scene.views) {
    const RenderResult out = r.render(v.T_CtoW, vga);
    savePreview(dir / (GetParam() + "_" + v.name + ".png"), out);
    const ViewStats s = stats(out);
    std::cout << GetParam() << "/" << v.name << " VGA: blank " << 100 * s.blank << " %, "
              << s.corners << " corners\n";
    EXPECT_LT(s.blank, 0.05) << v.name;
    EXPECT_GT(s.corners, 300) << v.name;
    double mn, mx;
    cv::minMaxLoc(out.intensity, &mn, &mx);
    EXPECT_GE(mn, 0.0);
    EXPECT_LE(mx, 1.0);
  }
  // The small sensor of the rig, with its lens distortion.
  const RenderResult davis = r.render(scene.views.front().T_CtoW, test::davis240());
  savePreview(dir / (GetParam() + "_davis240.png"), davis);
  const ViewStats s = stats(davis);
  std::cout << GetParam() << " DAVIS240: blank " << 100 * s.blank << " %, " << s.corners << " corners\n";
  EXPECT_LT(s.blank, 0.05);
  EXPECT_GT(s.corners, 60);
}

INSTANTIATE_TEST_SUITE_P(Scenes, BundledScene, ::testing::Values("office", "street", "desk"));

// The lounge (scenes/lounge.yaml): third-party furniture with photographic textures, extracted
// from Debian's sweethome3d-furniture by tools/thirdparty_scene/make_lounge.py; skipped when
// it has not been extracted. Every texture is found, every piece of furniture stands inside the
// room (the script's placement: Sweet Home 3D's catalogue size in cm, y-up models turned to z
// up), the 20 pieces placed on the floor and the room touch z = 0, three pieces have their
// catalogue size along the right world axes at the listed place, the couch turns its back to
// the +x side (its front faces the television), and every view renders with few blank pixels
// and many corners.
TEST(LoungeScene, FurnitureStandsInsideTheRoomAndEveryViewRenders) {
  const auto root = esvio::test::sourceDir() / "scenes";
  if (!std::filesystem::exists(root / "thirdparty" / ".complete"))
    GTEST_SKIP() << "scenes/thirdparty/ absent (python3 tools/thirdparty_scene/make_lounge.py)";
  const Scene scene = Scene::load(root / "lounge.yaml");
  for (const std::string& m : scene.warnings.messages()) ADD_FAILURE() << m;
  ASSERT_EQ(scene.objects.size(), 25u);
  EXPECT_GE(scene.textures.size(), 20u);
  std::cout << "lounge: " << scene.triangleCount() << " triangles, " << scene.textures.size()
            << " textures\n";
  auto worldVertices = [](const SceneObject& obj) {
    std::vector<Eigen::Vector3d> w;
    for (const MeshPart& part : obj.model.parts)
      for (const Eigen::Vector3f& v : part.positions)
        w.push_back(obj.T_MtoW * Eigen::Vector3d(obj.scale.cwiseProduct(v.cast<double>())));
    return w;
  };
  std::vector<Eigen::Vector3d> lo(scene.objects.size()), hi(scene.objects.size());
  int on_floor = 0;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& obj = scene.objects[i];
    lo[i] = Eigen::Vector3d::Constant(1e9);
    hi[i] = -lo[i];
    for (const Eigen::Vector3d& w : worldVertices(obj)) {
      lo[i] = lo[i].cwiseMin(w);
      hi[i] = hi[i].cwiseMax(w);
    }
    const double slack = 0.01;
    EXPECT_GE(lo[i].x(), -3.5 - slack) << obj.model.file;
    EXPECT_LE(hi[i].x(), 3.5 + slack) << obj.model.file;
    EXPECT_GE(lo[i].y(), -3.0 - slack) << obj.model.file;
    EXPECT_LE(hi[i].y(), 3.0 + slack) << obj.model.file;
    EXPECT_GE(lo[i].z(), -0.001) << obj.model.file;
    EXPECT_LE(hi[i].z(), 2.8 + slack) << obj.model.file;
    on_floor += std::abs(lo[i].z()) < 0.001 ? 1 : 0;
  }
  EXPECT_EQ(on_floor, 21);
  // (scene index, centre x, y, world extents x, y, z [m]): a bookcase (yaw 0: width along x),
  // the television cabinet (yaw 90: width along y), the pool table (yaw 90); catalogue sizes.
  const struct {
    size_t i;
    double x, y, ex, ey, ez;
  } pieces[] = {{1, -2.6, 2.8, 0.898, 0.347, 2.21},
                {6, -3.15, 0.2, 0.693, 1.354, 1.6},
                {13, 2.0, -0.6, 1.392, 2.56, 0.823}};
  for (const auto& p : pieces) {
    const Eigen::Vector3d c = 0.5 * (lo[p.i] + hi[p.i]), e = hi[p.i] - lo[p.i];
    const std::string& f = scene.objects[p.i].model.file;
    EXPECT_NEAR(c.x(), p.x, 1e-3) << f;
    EXPECT_NEAR(c.y(), p.y, 1e-3) << f;
    EXPECT_NEAR(e.x(), p.ex, 1e-3) << f;
    EXPECT_NEAR(e.y(), p.ey, 1e-3) << f;
    EXPECT_NEAR(e.z(), p.ez, 1e-3) << f;
  }
  {
    // The couch (index 10, yaw -90: its front faces -x): the backrest, the vertices above its
    // seat, lies on the +x side of its box.
    const size_t couch = 10;
    ASSERT_NE(scene.objects[couch].model.file.find("couch2"), std::string::npos);
    double sx = 0.0;
    int n = 0;
    for (const Eigen::Vector3d& w : worldVertices(scene.objects[couch]))
      if (w.z() > 0.7 * hi[couch].z()) {
        sx += w.x();
        ++n;
      }
    ASSERT_GT(n, 0);
    EXPECT_GT(sx / n, 0.5 * (lo[couch].x() + hi[couch].x()) + 0.2);
  }
  Renderer r(context(), scene);
  const core::CameraModel vga = test::pinhole(640, 480, 320.0, 319.5, 239.5);
  const auto dir = esvio::test::scratchDir();
  ASSERT_EQ(scene.views.size(), 3u);
  for (const SceneView& v : scene.views) {
    const RenderResult out = r.render(v.T_CtoW, vga);
    savePreview(dir / ("lounge_" + v.name + ".png"), out);
    const ViewStats s = stats(out);
    std::cout << "lounge/" << v.name << " VGA: blank " << 100 * s.blank << " %, " << s.corners
              << " corners\n";
    EXPECT_LT(s.blank, 0.01) << v.name;
    EXPECT_GT(s.corners, 300) << v.name;
  }
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

TEST(RenderDeterminism, TwoRendersAreBitIdentical) {
  const Scene scene = Scene::load(esvio::test::sourceDir() / "scenes" / "office.yaml");
  const core::Pose T = scene.views.front().T_CtoW;
  Renderer r1(context(), scene);
  const RenderResult a = r1.render(T, test::davis240());
  const RenderResult b = r1.render(T, test::davis240());
  // A fresh renderer (new uploads, new framebuffer) must agree too, also after other sizes.
  Renderer r2(context(), scene);
  r2.render(T, test::pinhole(320, 240, 200, 160, 120));
  const RenderResult c = r2.render(T, test::davis240());
  EXPECT_TRUE(identical(a.intensity, b.intensity));
  EXPECT_TRUE(identical(a.depth, b.depth));
  EXPECT_TRUE(identical(a.intensity, c.intensity));
  EXPECT_TRUE(identical(a.depth, c.depth));
}

}  // namespace
}  // namespace esvio::render

namespace esvio::render {
namespace {

// Frustum culling skips parts, never pixels: on a scene of 301 parts, every view renders bit for
// bit what the renderer without culling renders (pinhole VGA and the radtan DAVIS240, whose
// pinhole render is wider than its image), while most spheres are culled.
TEST(RenderCulling, ClutterSceneIsBitIdenticalWithAndWithoutCulling) {
  ClutterOptions co;
  co.objects = 300;
  co.rings = 4;
  const Scene scene = makeClutterScene(co);
  ASSERT_EQ(scene.objects.size(), 301u);
  ASSERT_EQ(scene.triangleCount(), 12u + 300u * 64u);
  RendererOptions on, off;
  off.frustum_culling = false;
  Renderer r_on(context(), scene, on), r_off(context(), scene, off);
  const core::CameraModel cams[2] = {test::pinhole(640, 480, 320.0, 319.5, 239.5),
                                     test::davis240()};
  int views = 0;
  for (const SceneView& v : scene.views)
    for (const core::CameraModel& cam : cams) {
      const RenderResult a = r_on.render(v.T_CtoW, cam);
      const RenderStats st = r_on.lastStats();
      const RenderResult b = r_off.render(v.T_CtoW, cam);
      EXPECT_TRUE(identical(a.intensity, b.intensity)) << v.name;
      EXPECT_TRUE(identical(a.depth, b.depth)) << v.name;
      EXPECT_EQ(st.parts_drawn + st.parts_culled, 301) << v.name;
      EXPECT_EQ(r_off.lastStats().parts_culled, 0);
      // A 90-degree view (fx = w / 2) from the centre sees about a quarter of the spheres.
      EXPECT_GT(st.parts_culled, 150) << v.name;
      EXPECT_GT(st.parts_drawn, 40) << v.name;
      ++views;
    }
  EXPECT_EQ(views, 8);
}

}  // namespace
}  // namespace esvio::render
