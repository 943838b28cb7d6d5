add_executable(esvio_fidelity_report main.cpp)
target_link_libraries(esvio_fidelity_report PRIVATE VoxelESVIO::simulation VoxelESVIO::io esvio_tool_common)
esvio_warnings(esvio_fidelity_report)
install(TARGETS esvio_fidelity_report RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
