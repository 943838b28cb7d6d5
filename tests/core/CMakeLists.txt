esvio_test(NAME test_core
  SOURCES test_so3.cpp test_pose.cpp test_camera.cpp test_order_statistics.cpp
          test_imu_interpolation.cpp test_umeyama.cpp
  DEPS VoxelESVIO::core ${OpenCV_LIBS})
