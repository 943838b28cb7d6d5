find_package(nlohmann_json 3 REQUIRED)
# The pipeline facade and esvio_run end to end. The CLI tests run the built esvio_sim, esvio_run
# and esvio_eval binaries (ESVIO_TOOLS_DIR).
esvio_test(NAME test_pipeline
  SOURCES test_pipeline_units.cpp test_esvio_run.cpp test_esvio_run_map_points.cpp
          test_input_faults.cpp test_run_faults.cpp test_config_ranges.cpp test_ci_skip_list.cpp
          test_esvio_run_outputs.cpp test_options_table.cpp
          ${PROJECT_SOURCE_DIR}/tools/esvio_run/run_outputs.cpp  # unit tests of its writers
  DEPS VoxelESVIO::pipeline VoxelESVIO::eval VoxelESVIO::io VoxelESVIO::simulation hdf5::hdf5
       nlohmann_json::nlohmann_json)
foreach(tool esvio_run esvio_sim esvio_eval)
  if(TARGET ${tool})
    add_dependencies(test_pipeline ${tool})
  endif()
endforeach()
