add_executable(esvio_noise_report main.cpp)
target_link_libraries(esvio_noise_report PRIVATE VoxelESVIO::io VoxelESVIO::eval esvio_tool_common
                      nlohmann_json::nlohmann_json)
esvio_warnings(esvio_noise_report)
install(TARGETS esvio_noise_report RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
