esvio_test(NAME test_core
  SOURCES test_so3.cpp test_pose.cpp test_camera.cpp
  DEPS VoxelESVIO::core ${OpenCV_LIBS})
