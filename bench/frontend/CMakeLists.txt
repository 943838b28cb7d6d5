esvio_bench(NAME bench_frontend SOURCES bench_frontend.cpp DEPS VoxelESVIO::frontend)
esvio_bench(NAME bench_frontend_replay SOURCES bench_frontend_replay.cpp DEPS VoxelESVIO::frontend VoxelESVIO::pipeline)
