# Front-end (paper Secs. "Event Processing" and "Tracking"): time surfaces, KLT stereo tracking,
# the gyro prediction. Depends on core types and OpenCV only, never on the filter
# or the simulator.
esvio_library(NAME frontend
  SOURCES time_surface.cpp image_geometry.cpp corner_response.cpp stereo_tracker.cpp
          gyro_integrator.cpp
          event_frontend.cpp
  DEPS VoxelESVIO::core opencv_core opencv_imgproc opencv_video opencv_calib3d)
