add_executable(esvio_sim main.cpp)
target_link_libraries(esvio_sim PRIVATE VoxelESVIO::simulation VoxelESVIO::io esvio_tool_common)
esvio_warnings(esvio_sim)
install(TARGETS esvio_sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
