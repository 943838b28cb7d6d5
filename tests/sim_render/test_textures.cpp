// Procedural textures: seeded and deterministic, and rich in corners without blank areas; the
// panels style's structure and contrast scaling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iostream>
#include <vector>
#include <opencv2/imgproc.hpp>

#include "simulator/render/procedural_texture.h"

namespace esvio::render {
namespace {

using S = TextureStyle;
const TextureStyle kAll[] = {S::kRectangles, S::kChecker, S::kText, S::kTiles, S::kPlanks,
                             S::kFacade, S::kAsphalt, S::kSky, S::kPanels};

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

TEST(ProceduralTexture, SameSeedSameImageOtherSeedOtherImage) {
  for (TextureStyle s : kAll) {
    for (bool colour : {false, true}) {
      const cv::Mat a = makeTexture(s, 256, 42, colour), b = makeTexture(s, 256, 42, colour);
      const cv::Mat c = makeTexture(s, 256, 43, colour);
      EXPECT_EQ(a.type(), colour ? CV_8UC3 : CV_8UC1);
      EXPECT_TRUE(same(a, b)) << toString(s);
      EXPECT_FALSE(same(a, c)) << toString(s);
    }
  }
}

TEST(ProceduralTexture, ManyCornersAndNoBlankAreas) {
  for (TextureStyle s : kAll) {
    const cv::Mat img = makeTexture(s, 512, 7, false);
    std::vector<cv::Point2f> pts;
    cv::goodFeaturesToTrack(img, pts, 5000, 0.01, 5);
    // Blank = a 32 x 32 block whose grey levels vary by less than 1 (std dev).
    int blank = 0, blocks = 0;
    for (int y = 0; y < 512; y += 32)
      for (int x = 0; x < 512; x += 32) {
        cv::Scalar mean, sd;
        cv::meanStdDev(img(cv::Rect(x, y, 32, 32)), mean, sd);
        blank += sd[0] < 1.0;
        ++blocks;
      }
    std::cout << toString(s) << ": " << pts.size() << " corners, " << blank << "/" << blocks
              << " blank blocks\n";
    if (s != TextureStyle::kSky) {
      EXPECT_GT(pts.size(), 150u) << toString(s);
    }
    EXPECT_LT(blank, blocks / 20) << toString(s);
  }
}

// kPanels (painted wall): boards, notes, switches and discs, each one flat tone, on a paint that
// varies only slowly. So nearly all of the image is flat and the rest is sharp edges; every tone
// lies in the 60..230 the style paints with, widened by its noise; and the contrast option scales
// each pixel's deviation from the mean exactly (up to the rounding to 8 bits).
TEST(ProceduralTexture, PanelsArePiecewiseFlatWithSharpEdgesAndBoundedTones) {
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const cv::Mat img = makeTexture(TextureStyle::kPanels, 512, seed, false);
    double lo = 0.0, hi = 0.0;
    cv::minMaxLoc(img, &lo, &hi);
    // Gradient magnitude per pixel (3x3 Sobel scaled to grey levels per pixel).
    cv::Mat gx, gy, mag;
    cv::Sobel(img, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
    cv::Sobel(img, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
    cv::magnitude(gx, gy, mag);
    std::vector<float> g(mag.begin<float>(), mag.end<float>());
    std::sort(g.begin(), g.end());
    const double p99 = g[g.size() * 99 / 100];
    const double flat =
        static_cast<double>(std::lower_bound(g.begin(), g.end(), 2.0f) - g.begin()) / g.size();
    std::cout << "panels seed " << seed << ": tones [" << lo << ", " << hi << "], |grad| p99 "
              << p99 << " max " << g.back() << ", flat (< 2 /px) " << flat << "\n";
    // Measured [57, 233] over these seeds: tones 60..230 (paint 140..180 with +-25 of slow
    // noise), the final +-4 of roughness and its cubic overshoot.
    EXPECT_GE(lo, 50.0) << seed;
    EXPECT_LE(hi, 240.0) << seed;
    // Measured 93-94 % flat, p99 35-53 and max 71-80 grey levels per pixel: a blank wall has no
    // edges, noise everywhere has no flat areas, soft blobs have no sharp edges.
    EXPECT_GT(flat, 0.90) << seed;
    EXPECT_GT(p99, 20.0) << seed;
    EXPECT_GT(g.back(), 50.0) << seed;

    // contrast 0.5: I' = round(m + 0.5 (I - m)) around the mean grey m of the full-contrast image.
    const cv::Mat half = makeTexture(TextureStyle::kPanels, 512, seed, false, 0.5);
    const double m = cv::mean(img)[0];
    double worst = 0.0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x)
        worst = std::max(worst, std::abs(half.at<uint8_t>(y, x) -
                                         (m + 0.5 * (img.at<uint8_t>(y, x) - m))));
    EXPECT_LE(worst, 0.5 + 1e-6) << seed;
    cv::Scalar mean_f, sd_f, mean_h, sd_h;
    cv::meanStdDev(img, mean_f, sd_f);
    cv::meanStdDev(half, mean_h, sd_h);
    EXPECT_NEAR(sd_h[0] / sd_f[0], 0.5, 0.01) << seed;
    EXPECT_NEAR(mean_h[0], mean_f[0], 0.5) << seed;
  }
}

TEST(ProceduralTexture, ParsesStyleNames) {
  for (TextureStyle s : kAll) {
    TextureStyle back{};
    ASSERT_TRUE(parseTextureStyle(toString(s), &back));
    EXPECT_EQ(back, s);
  }
  TextureStyle t{};
  EXPECT_FALSE(parseTextureStyle("marble", &t));
}

}  // namespace
}  // namespace esvio::render
