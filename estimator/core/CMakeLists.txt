esvio_library(NAME core
  SOURCES so3.cpp pose.cpp events.cpp imu.cpp imu_interpolation.cpp umeyama.cpp camera.cpp rig.cpp
  DEPS Eigen3::Eigen)
