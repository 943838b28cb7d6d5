# Fuzzing the text readers (fuzz_targets.h). Every build replays the corpus as an ordinary test;
# with -DESVIO_FUZZ=ON (clang, see the top-level CMakeLists.txt) each target is also a libFuzzer
# binary fuzz_<target>, e.g.
#   build/fuzz/tests/fuzz/fuzz_tum -runs=1000000 tests/fuzz/corpus/tum
set(ESVIO_FUZZ_IO_TARGETS tum esim_csv imu_csv rpg_events calibration ros_calibration meta_yaml)
set(ESVIO_FUZZ_PIPELINE_TARGETS pipeline_config gt_features)
esvio_test(NAME test_fuzz_corpus
  SOURCES test_fuzz_corpus.cpp fuzz_targets.cpp fuzz_targets_pipeline.cpp
  DEPS VoxelESVIO::io VoxelESVIO::pipeline)
if(ESVIO_FUZZ)
  foreach(t ${ESVIO_FUZZ_IO_TARGETS} ${ESVIO_FUZZ_PIPELINE_TARGETS})
    add_executable(fuzz_${t} fuzz_main.cpp fuzz_targets.cpp)
    target_include_directories(fuzz_${t} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_definitions(fuzz_${t} PRIVATE ESVIO_FUZZ_TARGET="${t}")
    target_link_libraries(fuzz_${t} PRIVATE VoxelESVIO::io)
    if(t IN_LIST ESVIO_FUZZ_PIPELINE_TARGETS)
      target_sources(fuzz_${t} PRIVATE fuzz_targets_pipeline.cpp)
      target_compile_definitions(fuzz_${t} PRIVATE ESVIO_FUZZ_PIPELINE)
      target_link_libraries(fuzz_${t} PRIVATE VoxelESVIO::pipeline)
    endif()
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    esvio_warnings(fuzz_${t})
  endforeach()
endif()
