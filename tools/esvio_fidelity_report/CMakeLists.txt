# The front-end's view of fidelity (track_fidelity.h) is a library of its own so that
# tests/simulation/test_track_fidelity can run it without the tool.
add_library(esvio_track_fidelity STATIC track_fidelity.cpp)
target_link_libraries(esvio_track_fidelity PUBLIC VoxelESVIO::simulation VoxelESVIO::frontend
  VoxelESVIO::frontend_eval)
target_include_directories(esvio_track_fidelity PUBLIC ${PROJECT_SOURCE_DIR})
esvio_warnings(esvio_track_fidelity)

add_executable(esvio_fidelity_report main.cpp)
target_link_libraries(esvio_fidelity_report PRIVATE esvio_track_fidelity VoxelESVIO::io
  esvio_tool_common)
esvio_warnings(esvio_fidelity_report)
install(TARGETS esvio_fidelity_report RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
