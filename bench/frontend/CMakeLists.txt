esvio_bench(NAME bench_frontend SOURCES bench_frontend.cpp DEPS VoxelESVIO::frontend)
