esvio_library(NAME sim_events
  SOURCES event_generator.cpp noise_model.cpp adaptive_sampler.cpp
  DEPS VoxelESVIO::core opencv_core opencv_imgproc)
