# Ground-truth motion for the simulator: SO(3) x R^3 cubic B-spline trajectories, random
# hand-held / driving generators, IMU synthesis. Depends on estimator/core only.
esvio_library(NAME sim_motion
  SOURCES se3_spline.cpp trajectory_generators.cpp imu_synthesizer.cpp
  DEPS VoxelESVIO::core)
