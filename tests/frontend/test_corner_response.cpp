// ShiTomasiResponse against cv::cornerMinEigenVal (the function it replaced in the detector):
// the same response to float rounding on every pixel, borders included (OpenCV sums the
// block in float, we in integers: 1e-5 of the image's largest response bounds the difference,
// measured at most 4.5e-7 on these images with gcc and 2.3e-6 on a weak-cornered one), for the block sizes,
// image sizes (tiny, odd widths the 4-wide loop does not divide) and contents a tracker meets,
// and the 3x3 local-maximum test against cv::dilate.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "estimator/frontend/corner_response.h"

using esvio::frontend::ShiTomasiResponse;

namespace {

cv::Mat randomImage(int w, int h, unsigned seed, bool smooth) {
  cv::Mat m(h, w, CV_8UC1);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> U(0, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>(U(rng));
  if (smooth) cv::GaussianBlur(m, m, cv::Size(5, 5), 0);
  return m;
}

// Bright rectangles with sharp corners on black: the strong, isolated corners of a time surface.
cv::Mat rectangles(int w, int h, unsigned seed) {
  cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> X(0, w - 1), Y(0, h - 1), V(60, 255);
  for (int k = 0; k < 40; ++k) {
    // One draw per statement: the order of function arguments is unspecified (gcc and clang
    // differ), and the image must be the same with either.
    const int x0 = X(rng), y0 = Y(rng), x1 = X(rng), y1 = Y(rng), v = V(rng);
    cv::rectangle(m, cv::Point(x0, y0), cv::Point(x1, y1), cv::Scalar(v), cv::FILLED);
  }
  cv::GaussianBlur(m, m, cv::Size(3, 3), 0);
  return m;
}

// Largest difference to OpenCV over the image, relative to OpenCV's maximum response.
double relativeDifference(const cv::Mat& img, int block) {
  cv::Mat ref;
  cv::cornerMinEigenVal(img, ref, block, 3);
  double ref_max = 0.0;
  cv::minMaxLoc(ref, nullptr, &ref_max);
  ShiTomasiResponse r;
  r.compute(img, block);
  EXPECT_EQ(r.response().size(), img.size());
  EXPECT_EQ(r.response().type(), CV_32FC1);
  double worst = 0.0;
  float mx = 0.0f;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      worst = std::max(worst, std::abs(double(r.response().at<float>(y, x)) - ref.at<float>(y, x)));
      mx = std::max(mx, r.response().at<float>(y, x));
    }
  EXPECT_EQ(r.maximum(), mx);  // the maximum is the response's own
  EXPECT_NEAR(r.maximum(), ref_max, 1e-5 * std::max(ref_max, 1e-12) + 1e-12);
  return ref_max > 0.0 ? worst / ref_max : worst;
}

}  // namespace

TEST(ShiTomasiResponse, EqualsOpenCvOnEveryPixelBordersIncluded) {
  struct Case {
    int w, h, block;
  };
  for (const Case c : {Case{640, 480, 3}, Case{241, 181, 3}, Case{33, 17, 5}, Case{7, 5, 7},
                       Case{2, 2, 3}, Case{3, 9, 3}, Case{40, 30, 31}, Case{123, 77, 9}})
    for (unsigned seed = 1; seed <= 2; ++seed) {
      SCOPED_TRACE(testing::Message() << c.w << "x" << c.h << " block " << c.block << " seed "
                                      << seed);
      EXPECT_LT(relativeDifference(randomImage(c.w, c.h, seed, false), c.block), 1e-5);
      EXPECT_LT(relativeDifference(randomImage(c.w, c.h, seed, true), c.block), 1e-5);
      EXPECT_LT(relativeDifference(rectangles(c.w, c.h, seed), c.block), 1e-5);
    }
}

TEST(ShiTomasiResponse, FlatImageHasNoResponse) {
  ShiTomasiResponse r;
  r.compute(cv::Mat(48, 64, CV_8UC1, cv::Scalar(77)), 3);
  EXPECT_EQ(r.maximum(), 0.0f);
  EXPECT_EQ(cv::countNonZero(r.response()), 0);
}

TEST(ShiTomasiResponse, LocalMaximumIsWhereTheDilationEqualsTheResponse) {
  const cv::Mat img = rectangles(160, 120, 7);
  ShiTomasiResponse r;
  r.compute(img, 3);
  cv::Mat dil;
  cv::dilate(r.response(), dil, cv::Mat());
  int maxima = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const bool ref = r.response().at<float>(y, x) == dil.at<float>(y, x);
      ASSERT_EQ(r.isLocalMaximum(x, y), ref) << x << "," << y;
      maxima += ref;
    }
  EXPECT_GT(maxima, 20);  // the test image has corners to find
}

TEST(ShiTomasiResponse, RefusesWhatItCannotCompute) {
  ShiTomasiResponse r;
  EXPECT_THROW(r.compute(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)), 3), std::invalid_argument);
  EXPECT_THROW(r.compute(cv::Mat(1, 10, CV_8UC1, cv::Scalar(0)), 3), std::invalid_argument);
  EXPECT_THROW(r.compute(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), 4), std::invalid_argument);
  EXPECT_THROW(r.compute(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), 33), std::invalid_argument);
}

TEST(ShiTomasiResponse, LocalMaximaEqualTheBruteForceSelection) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> U(0, 3);
  for (const cv::Size sz : {cv::Size(160, 120), cv::Size(37, 23), cv::Size(5, 4), cv::Size(2, 2)})
    for (int border : {0, 1, 4}) {
      SCOPED_TRACE(testing::Message() << sz << " border " << border);
      const cv::Mat img = rectangles(sz.width, sz.height, 11);
      ShiTomasiResponse r;
      r.compute(img, 3);
      cv::Mat mask(sz, CV_8UC1);
      for (int y = 0; y < sz.height; ++y)
        for (int x = 0; x < sz.width; ++x) mask.at<uint8_t>(y, x) = U(rng) ? 255 : 0;
      const float thr = 0.01f * r.maximum();
      std::vector<ShiTomasiResponse::Candidate> got;
      r.localMaxima(thr, mask, border, &got);
      std::vector<ShiTomasiResponse::Candidate> want;
      for (int y = border; y < sz.height - border; ++y)
        for (int x = border; x < sz.width - border; ++x)
          if (r.response().at<float>(y, x) >= thr && mask.at<uint8_t>(y, x) &&
              r.isLocalMaximum(x, y))
            want.push_back({r.response().at<float>(y, x), x, y});
      ASSERT_EQ(got.size(), want.size());
      for (size_t k = 0; k < got.size(); ++k) {
        EXPECT_EQ(got[k].x, want[k].x);
        EXPECT_EQ(got[k].y, want[k].y);
        EXPECT_EQ(got[k].score, want[k].score);
      }
      if (sz.width >= 37 && border <= 1) {
        EXPECT_GT(got.size(), 5u);
      }
    }
}
