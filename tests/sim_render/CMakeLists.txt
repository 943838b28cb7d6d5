esvio_test(NAME test_sim_render
  SOURCES test_draw_order.cpp test_geometry.cpp test_half_pixel.cpp test_loading.cpp test_targets.cpp test_scenes.cpp test_texture_footprint.cpp test_textures.cpp
          test_luminance_textures.cpp
  DEPS VoxelESVIO::sim_render VoxelESVIO::core ${OpenCV_LIBS})
