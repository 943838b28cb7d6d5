#pragma once
// The camera the voxel-map tests and bench/voxelmap look through: a 640x480 pinhole,
// fx = fy = 320, at p_CinG with its optical axis horizontal at `yaw` (x right, y down,
// z forward). Header-only, shared by tests/voxelmap and bench/voxelmap.
#include <cmath>

#include "estimator/voxelmap/point_selector.h"

namespace esvio::voxelmap::test_support {

inline Frustum::Camera pinhole(const Vec3& p_CinG, double yaw) {
  Frustum::Camera c;
  Eigen::Matrix3d R_CtoG;
  R_CtoG.col(0) = Vec3(std::sin(yaw), -std::cos(yaw), 0.0);
  R_CtoG.col(1) = Vec3(0.0, 0.0, -1.0);
  R_CtoG.col(2) = Vec3(std::cos(yaw), std::sin(yaw), 0.0);
  c.R_GtoC = R_CtoG.transpose();
  c.p_GinC = -c.R_GtoC * p_CinG;
  c.fx = c.fy = 320;
  c.cx = 320;
  c.cy = 240;
  c.width = 640;
  c.height = 480;
  return c;
}

}  // namespace esvio::voxelmap::test_support
