// Texture storage (RendererOptions::textures). kLuminance stores a texture used only by grey
// materials as its luminance: its images equal kLinearFloat's (every texture decoded with the
// exact sRGB curve, linear float RGB) to float rounding, on the bundled scenes from their views,
// with and without supersampling and lens distortion, where minification reads the mip levels.
// A texture that a coloured material uses stays sRGB8: that scene's image is kSrgb8's bit for
// bit. kSrgb8 itself, llvmpipe's sRGB sampling, is within 1 % of the exact decode.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "simulator/render/renderer.h"
#include "tests/sim_render/render_fixtures.h"
#include "tests/test_util.h"

namespace esvio::render {
namespace {

using test::context;
using Storage = RendererOptions::TextureStorage;

// Largest relative difference of two intensity images (floored at 1e-3 of full scale).
double worstRelative(const cv::Mat& a, const cv::Mat& b) {
  double worst = 0.0;
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x) {
      const double ia = a.at<float>(y, x), ib = b.at<float>(y, x);
      worst = std::max(worst, std::abs(ia - ib) / std::max(ia, 1e-3));
    }
  return worst;
}

TEST(LuminanceTextures, GreyMaterialsGiveTheExactlyDecodedImageToFloatRounding) {
  for (const char* name : {"office", "desk"}) {
    const Scene scene =
        Scene::load(esvio::test::sourceDir() / "scenes" / (std::string(name) + ".yaml"));
    for (int k : {1, 2}) {
      RendererOptions lin, lum, srgb;
      lin.supersampling = lum.supersampling = srgb.supersampling = k;
      lin.textures = Storage::kLinearFloat;
      srgb.textures = Storage::kSrgb8;
      Renderer r_lin(context(), scene, lin), r_lum(context(), scene, lum),
          r_srgb(context(), scene, srgb);
      EXPECT_GT(r_lum.luminanceTextureCount(), 0) << name;
      EXPECT_EQ(r_srgb.luminanceTextureCount(), 0);
      for (const auto& cam : {test::pinhole(320, 240, 250.0, 159.5, 119.5), test::davis240()})
        for (const auto& view : scene.views) {
          const RenderResult a = r_lin.render(view.T_CtoW, cam);
          const RenderResult b = r_lum.render(view.T_CtoW, cam);
          const RenderResult c = r_srgb.render(view.T_CtoW, cam);
          EXPECT_LT(worstRelative(a.intensity, b.intensity), 1e-5)
              << name << " k " << k << " camera " << cam.width();
          // The exact decode is not llvmpipe's (so the test above compares two real paths), and
          // llvmpipe's is within 1 % of it (measured 0.66-0.72 %).
          const double srgb_off = worstRelative(a.intensity, c.intensity);
          EXPECT_GT(srgb_off, 1e-3) << name << " k " << k << " camera " << cam.width();
          EXPECT_LT(srgb_off, 0.01) << name << " k " << k << " camera " << cam.width();
        }
    }
  }
}

TEST(LuminanceTextures, TexturesOfColouredMaterialsStaySrgb) {
  // The desk scene with every material tinted: no texture may become luminance, and the images
  // are kSrgb8's bit for bit.
  const Scene grey = Scene::load(esvio::test::sourceDir() / "scenes" / "desk.yaml");
  Scene tinted = grey;
  for (SceneObject& o : tinted.objects)
    for (Material& m : o.model.materials) m.diffuse = Eigen::Vector3f(0.9f, 0.7f, 0.5f);
  RendererOptions srgb;
  srgb.textures = Storage::kSrgb8;
  Renderer r_lum(context(), tinted, RendererOptions{}), r_srgb(context(), tinted, srgb);
  EXPECT_EQ(r_lum.luminanceTextureCount(), 0);
  const core::CameraModel cam = test::davis240();
  for (const auto& view : grey.views) {
    const RenderResult a = r_lum.render(view.T_CtoW, cam), b = r_srgb.render(view.T_CtoW, cam);
    ASSERT_EQ(a.intensity.total(), b.intensity.total());
    EXPECT_EQ(std::memcmp(a.intensity.data, b.intensity.data,
                          a.intensity.total() * a.intensity.elemSize()),
              0);
  }
}

TEST(LuminanceTextures, ATextureSharedWithAColouredMaterialStaysSrgb) {
  // A tinted copy of the desk's crate shares the crate's texture with the grey original: that
  // texture must stay sRGB8 (one luminance texture fewer), the others are unaffected.
  const Scene grey = Scene::load(esvio::test::sourceDir() / "scenes" / "desk.yaml");
  ASSERT_GE(grey.objects.size(), 2u);
  Scene shared = grey;
  SceneObject copy = grey.objects[1];  // the crate (scenes/desk.yaml), with a texture
  bool textured = false;
  for (Material& m : copy.model.materials) {
    textured = textured || m.texture >= 0;
    m.diffuse = Eigen::Vector3f(0.9f, 0.7f, 0.5f);
  }
  ASSERT_TRUE(textured);
  copy.T_MtoW.p += core::Vec3(0.0, 0.3, 0.0);
  shared.objects.push_back(copy);
  Renderer r_grey(context(), grey, RendererOptions{}), r_shared(context(), shared, RendererOptions{});
  EXPECT_GT(r_grey.luminanceTextureCount(), 0);
  EXPECT_EQ(r_shared.luminanceTextureCount(), r_grey.luminanceTextureCount() - 1);
}

}  // namespace
}  // namespace esvio::render
