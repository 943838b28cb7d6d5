#pragma once
// Shi-Tomasi corner response of an 8-bit image (Shi & Tomasi 1994; the detector of the paper's
// "Tracking" section): at each pixel the smaller eigenvalue of the structure tensor
//   M = sum over a block_size x block_size window of [Ix^2  IxIy; IxIy  Iy^2],
// with Ix, Iy the 3x3 Sobel derivatives, i.e. exactly the quantity cv::cornerMinEigenVal(image,
// dst, block_size, 3) returns: the same scale (each derivative divided by 4 block_size 255) and
// the same reflect-101 borders, so thresholds and responses read the same. It differs from
// OpenCV's only in rounding (below 1e-6 of the image's maximum response; tested).
//
// Why not OpenCV's: cv::cornerMinEigenVal + cv::minMaxLoc + cv::dilate cost 1.6 ms per VGA
// time surface (bench_frontend's baseline, one thread), against 0.5 ms here. Here the derivatives and window sums stay in integers (exact), one pass writes the
// response and its maximum, and the 3x3 non-maximum test is done only where a caller asks
// (a candidate above threshold), not as a dilation of the whole image.
#include <opencv2/core.hpp>
#include <vector>

namespace esvio::frontend {

class ShiTomasiResponse {
 public:
  /// image: CV_8UC1, at least 2x2. block_size: odd, 3..31 (StereoTrackerOptions::block_size).
  void compute(const cv::Mat& image, int block_size);
  /// CV_32FC1, the image's size.
  const cv::Mat& response() const { return eig_; }
  /// The largest response of the image (0 for a flat image).
  float maximum() const { return max_; }
  /// The response at (x, y) is not below any of its up to 8 neighbours inside the image (what
  /// "equal to its 3x3 dilation" means, as cv::goodFeaturesToTrack tests it).
  bool isLocalMaximum(int x, int y) const;

  struct Candidate {
    float score;
    int x, y;
  };
  /// Appends, in row-major order, every pixel at least `border` px inside the image whose
  /// response is >= threshold, whose mask byte (CV_8UC1, the image's size) is non-zero, and
  /// which isLocalMaximum: the candidates of cv::goodFeaturesToTrack's selection. Four pixels
  /// at a time without branches (SSE2) where it can; the result is the same either way.
  void localMaxima(float threshold, const cv::Mat& mask, int border,
                   std::vector<Candidate>* out) const;

 private:
  /// Sobel, products and horizontal window sums of image row j into ring slot j % (2r + 1).
  void windowSumsOfRow(const cv::Mat& image, int j, int r);
  /// The window sums of output row y (rows y - r .. y + r, reflected) into axx_, axy_, ayy_.
  void verticalSums(int y, int r, int H, int W);
  /// The response of one row from axx_ / axy_ / ayy_; returns the row's maximum (or 0).
  float eigenvalueRow(float* e, int W, float s2) const;

  cv::Mat eig_;
  float max_ = 0.0f;
  // Row scratch reused across frames (no allocation per frame once the size is known).
  std::vector<int16_t> vs_, vd_, gx_, gy_;
  std::vector<int32_t> pxx_, pxy_, pyy_;
  std::vector<int> col_;
  std::vector<int32_t> hxx_, hxy_, hyy_;  ///< ring of 2r + 1 rows of horizontal window sums
  std::vector<int32_t> axx_, axy_, ayy_;  ///< the current output row's window sums
};

}  // namespace esvio::frontend
