esvio_test(NAME test_simulation
  SOURCES test_simulation.cpp test_rig_presets.cpp test_noise_config.cpp test_bundled_scenes.cpp test_gt_features.cpp test_input_checks.cpp test_fidelity.cpp
  DEPS VoxelESVIO::simulation VoxelESVIO::io)
# The CLI test runs the built esvio_sim binary.
if(TARGET esvio_sim)
  add_dependencies(test_simulation esvio_sim)
endif()
# The front-end on fast vs reference events; the library lives with esvio_fidelity_report.
if(TARGET esvio_track_fidelity)
  esvio_test(NAME test_track_fidelity SOURCES test_track_fidelity.cpp DEPS esvio_track_fidelity)
endif()
