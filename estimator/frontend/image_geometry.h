#pragma once
// The tracker's working image of one camera and its relation to the raw sensor.
//   raw mode:         working image = raw (distorted) sensor image; uv_work = uv_raw.
//   undistorted mode: working image = ideal pinhole image with intrinsics K_work and no
//                     distortion, resampled from the raw image: uv_work = K_work xn and
//                     uv_raw = CameraModel::distort(xn). KLT then sees straight lines and a
//                     distortion-free epipolar geometry on strongly distorted sensors.
// Feature pixels are always reported in raw coordinates (toRaw), which is what the back-end's
// camera model expects.
#include <opencv2/core.hpp>

#include "estimator/core/camera.h"

namespace esvio::frontend {

class ImageGeometry {
 public:
  ImageGeometry() = default;
  /// Raw mode.
  explicit ImageGeometry(const core::CameraModel& camera);
  /// Undistorted mode with working intrinsics (fx, fy, cx, cy) and the raw image size. Builds the
  /// resampling maps (one CameraModel::distort per pixel, once).
  ImageGeometry(const core::CameraModel& camera, const core::Vec4& K_work);

  bool undistorts() const { return undistort_; }
  const core::CameraModel& camera() const { return cam_; }
  int width() const { return cam_.width(); }
  int height() const { return cam_.height(); }
  /// Mean focal length of the working image [px], to turn pixel thresholds into normalised ones.
  double focal() const;

  /// Working pixel -> normalised undistorted coordinates; false when undistortion fails.
  bool toNormalised(const core::Vec2& uv_work, core::Vec2* xn) const;
  /// Normalised -> working pixel.
  core::Vec2 fromNormalised(const core::Vec2& xn) const;
  /// Working pixel -> raw distorted pixel.
  core::Vec2 toRaw(const core::Vec2& uv_work) const;
  /// Raw -> working image (a copy in raw mode, cv::remap with bilinear interpolation otherwise;
  /// working pixels whose raw source is off the sensor are 0).
  void toWorking(const cv::Mat& raw, cv::Mat* work) const;

 private:
  core::CameraModel cam_;
  bool undistort_ = false;
  core::Vec4 K_ = core::Vec4::Zero();
  cv::Mat map1_, map2_;  ///< fixed-point maps for cv::remap
};

}  // namespace esvio::frontend
