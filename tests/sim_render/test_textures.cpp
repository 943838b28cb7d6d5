// Procedural textures: seeded and deterministic, and rich in corners without blank areas.
#include <gtest/gtest.h>

#include <cstring>
#include <opencv2/imgproc.hpp>

#include "simulator/render/procedural_texture.h"

namespace esvio::render {
namespace {

const TextureStyle kAll[] = {TextureStyle::kRectangles, TextureStyle::kChecker, TextureStyle::kText,
                             TextureStyle::kTiles,      TextureStyle::kPlanks,  TextureStyle::kFacade,
                             TextureStyle::kAsphalt,    TextureStyle::kSky};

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
