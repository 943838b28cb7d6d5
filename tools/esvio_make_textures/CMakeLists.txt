add_executable(esvio_make_textures main.cpp scene_meshes.cpp)
target_link_libraries(esvio_make_textures PRIVATE VoxelESVIO::sim_render esvio_tool_common ${OpenCV_LIBS})
esvio_warnings(esvio_make_textures)
