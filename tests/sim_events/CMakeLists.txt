esvio_test(NAME test_sim_events
  SOURCES test_event_generator.cpp test_noise_model.cpp test_time_sort.cpp test_band_scan.cpp
  DEPS VoxelESVIO::sim_events)
