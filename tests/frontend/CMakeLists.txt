find_package(nlohmann_json 3 REQUIRED)
esvio_test(NAME test_frontend
  SOURCES test_frontend_units.cpp test_corner_response.cpp test_track_truth.cpp test_frontend_sim.cpp test_track_report.cpp
          test_track_report_faults.cpp
  DEPS VoxelESVIO::frontend VoxelESVIO::frontend_eval VoxelESVIO::simulation
       nlohmann_json::nlohmann_json hdf5::hdf5)
# The report test runs the built tool.
if(TARGET esvio_track_report)
  add_dependencies(test_frontend esvio_track_report)
endif()
