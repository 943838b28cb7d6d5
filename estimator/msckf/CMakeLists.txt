esvio_library(NAME msckf
  SOURCES state.cpp propagator.cpp feature_database.cpp measurement.cpp triangulator.cpp
          chi_square.cpp updater_msckf.cpp updater_gate.cpp keyframe_policy.cpp initializer.cpp
          dynamic_initializer.cpp dynamic_init_geometry.cpp dynamic_init_sfm.cpp dynamic_init_ba.cpp
          dynamic_init_imu.cpp dynamic_init_velocity.cpp prior_stds.cpp updater_map_points.cpp fault_monitor.cpp msckf.cpp
  DEPS VoxelESVIO::core VoxelESVIO::voxelmap
  PRIVATE_DEPS Threads::Threads)
