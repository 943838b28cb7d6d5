# Front-end (paper Secs. "Event Processing" and "Tracking"): time surfaces, KLT stereo tracking,
# the front-end's feature database. Depends on core types and OpenCV only, never on the filter
# or the simulator.
esvio_library(NAME frontend
  SOURCES time_surface.cpp image_geometry.cpp stereo_tracker.cpp feature_database.cpp
          gyro_integrator.cpp
          event_frontend.cpp
  DEPS VoxelESVIO::core opencv_core opencv_imgproc opencv_video opencv_calib3d)
