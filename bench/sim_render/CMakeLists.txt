esvio_bench(NAME bench_render SOURCES bench_render.cpp DEPS VoxelESVIO::sim_render ${OpenCV_LIBS})
