esvio_test(NAME test_sim_motion
  SOURCES test_se3_spline.cpp test_trajectory_generators.cpp test_imu_synthesizer.cpp
  DEPS VoxelESVIO::sim_motion)
