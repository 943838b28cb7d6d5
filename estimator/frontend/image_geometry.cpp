#include "estimator/frontend/image_geometry.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace esvio::frontend {

ImageGeometry::ImageGeometry(const core::CameraModel& camera) : cam_(camera) {
  if (const std::string e = cam_.validate(); !e.empty())
    throw std::invalid_argument("ImageGeometry: camera " + e);
  K_ = cam_.intrinsics();
}

ImageGeometry::ImageGeometry(const core::CameraModel& camera, const core::Vec4& K_work)
    : ImageGeometry(camera) {
  if (!(K_work[0] > 0 && K_work[1] > 0 && K_work.allFinite()))
    throw std::invalid_argument("ImageGeometry: K_work: focal lengths must be positive");
  undistort_ = true;
  K_ = K_work;
  // Map of working pixel -> raw pixel (what cv::remap samples), the same mapping as
  // cv::initUndistortRectifyMap with R = I, but through core::CameraModel so both distortion
  // models (radtan, equidistant) share one code path.
  cv::Mat mapx(height(), width(), CV_32FC1), mapy(height(), width(), CV_32FC1);
  for (int v = 0; v < height(); ++v)
    for (int u = 0; u < width(); ++u) {
      const core::Vec2 uv = toRaw(core::Vec2(u, v));
      mapx.at<float>(v, u) = static_cast<float>(uv.x());
      mapy.at<float>(v, u) = static_cast<float>(uv.y());
    }
  cv::convertMaps(mapx, mapy, map1_, map2_, CV_16SC2);
}

double ImageGeometry::focal() const { return 0.5 * (K_[0] + K_[1]); }

bool ImageGeometry::toNormalised(const core::Vec2& uv, core::Vec2* xn) const {
  if (!undistort_) return cam_.undistort(uv, xn);
  *xn = core::Vec2((uv.x() - K_[2]) / K_[0], (uv.y() - K_[3]) / K_[1]);
  return true;
}

core::Vec2 ImageGeometry::fromNormalised(const core::Vec2& xn) const {
  if (!undistort_) return cam_.distort(xn);
  return core::Vec2(K_[0] * xn.x() + K_[2], K_[1] * xn.y() + K_[3]);
}

core::Vec2 ImageGeometry::toRaw(const core::Vec2& uv) const {
  if (!undistort_) return uv;
  return cam_.distort(core::Vec2((uv.x() - K_[2]) / K_[0], (uv.y() - K_[3]) / K_[1]));
}

void ImageGeometry::toWorking(const cv::Mat& raw, cv::Mat* work) const {
  if (!undistort_) {
    raw.copyTo(*work);
    return;
  }
  cv::remap(raw, *work, map1_, map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
}

}  // namespace esvio::frontend
