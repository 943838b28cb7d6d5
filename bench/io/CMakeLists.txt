esvio_bench(NAME bench_io SOURCES bench_dsec_h5.cpp DEPS VoxelESVIO::io)
