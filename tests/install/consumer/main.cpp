// A program outside the project that uses the installed VoxelESVIO libraries.
#include <cmath>
#include <cstdio>
#include <fstream>

#include "estimator/core/camera.h"
#include "estimator/core/pose.h"
#include "estimator/io/trajectory_io.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  using namespace esvio;
  std::ofstream(argv[1]) << "# t tx ty tz qx qy qz qw\n"
                            "0.0 0 0 0 0 0 0 1\n0.1 1 0 0 0 0 0 1\n0.2 2 0 0 0 0 0 1\n";
  const core::Trajectory traj = io::readTrajectory(argv[1]);
  const core::CameraModel cam(640, 480, core::Vec4(320, 320, 319.5, 239.5),
                              core::DistortionModel::kRadTan, core::Vec4::Zero());
  core::Vec2 uv;
  if (!cam.project(Eigen::Vector3d(0, 0, 2), &uv) || std::abs(uv.x() - 319.5) > 1e-12) return 1;
  if (std::abs(core::logSO3(core::expSO3(core::Vec3(0.1, 0.2, 0.3))).z() - 0.3) > 1e-12) return 1;
  std::printf("consumer ok: %zu poses\n", traj.size());
  return 0;
}
