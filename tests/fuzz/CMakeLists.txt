# Fuzzing the text readers (fuzz_targets.h). Every build replays the corpus as an ordinary test;
# with -DESVIO_FUZZ=ON (clang, see the top-level CMakeLists.txt) each target is also a libFuzzer
# binary fuzz_<target>, e.g.
#   build/fuzz/tests/fuzz/fuzz_tum -runs=1000000 tests/fuzz/corpus/tum
set(ESVIO_FUZZ_IO_TARGETS tum esim_csv imu_csv rpg_events calibration ros_calibration meta_yaml
    gt_features dsec_h5 prophesee_raw aedat4 ros_messages)
set(ESVIO_FUZZ_PIPELINE_TARGETS pipeline_config)
set(ESVIO_FUZZ_SIM_TARGETS scene_yaml)
esvio_test(NAME test_fuzz_corpus
  SOURCES test_fuzz_corpus.cpp fuzz_targets.cpp fuzz_targets_h5.cpp fuzz_targets_pipeline.cpp
          fuzz_targets_sim.cpp fuzz_targets_event_files.cpp
  DEPS VoxelESVIO::io VoxelESVIO::pipeline VoxelESVIO::sim_render hdf5::hdf5)
if(ESVIO_FUZZ)
  foreach(t ${ESVIO_FUZZ_IO_TARGETS} ${ESVIO_FUZZ_PIPELINE_TARGETS} ${ESVIO_FUZZ_SIM_TARGETS})
    # fuzz_targets_pipeline.cpp holds targets(); the io and sim binaries do not need it.
    add_executable(fuzz_${t} fuzz_main.cpp fuzz_targets.cpp fuzz_targets_h5.cpp
                   fuzz_targets_event_files.cpp)
    target_include_directories(fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(fuzz_${t} PRIVATE ESVIO_FUZZ_TARGET="${t}")
    target_link_libraries(fuzz_${t} PRIVATE VoxelESVIO::io hdf5::hdf5)
    if(t IN_LIST ESVIO_FUZZ_PIPELINE_TARGETS)
      target_sources(fuzz_${t} PRIVATE fuzz_targets_pipeline.cpp fuzz_targets_sim.cpp)
      target_compile_definitions(fuzz_${t} PRIVATE ESVIO_FUZZ_PIPELINE)
      target_link_libraries(fuzz_${t} PRIVATE VoxelESVIO::pipeline VoxelESVIO::sim_render)
    elseif(t IN_LIST ESVIO_FUZZ_SIM_TARGETS)
      target_sources(fuzz_${t} PRIVATE fuzz_targets_sim.cpp)
      target_compile_definitions(fuzz_${t} PRIVATE ESVIO_FUZZ_SIM)
      target_link_libraries(fuzz_${t} PRIVATE VoxelESVIO::sim_render)
    endif()
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    esvio_warnings(fuzz_${t})
  endforeach()
endif()
