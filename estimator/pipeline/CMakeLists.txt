# The estimator as one object (paper Fig. 1 minus the voxel map): event front-end -> MSCKF, fed
# from a dataset directory by DatasetRunner. See README.md for the measured accuracy.
esvio_library(NAME pipeline
  SOURCES pipeline_options.cpp options_table.cpp pipeline_config.cpp
          ground_truth_init.cpp odometry.cpp dataset_runner.cpp
  DEPS VoxelESVIO::core VoxelESVIO::io VoxelESVIO::frontend VoxelESVIO::msckf
  PRIVATE_DEPS yaml-cpp)
