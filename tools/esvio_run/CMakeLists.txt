# esvio_run: the odometry on a dataset directory -> TUM trajectory (see main.cpp).
add_executable(esvio_run main.cpp run_outputs.cpp)
target_include_directories(esvio_run PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(esvio_run PRIVATE VoxelESVIO::pipeline VoxelESVIO::eval VoxelESVIO::io esvio_tool_common
  nlohmann_json::nlohmann_json)
esvio_warnings(esvio_run)
install(TARGETS esvio_run RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
