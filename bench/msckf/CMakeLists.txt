esvio_bench(NAME bench_msckf SOURCES bench_msckf.cpp DEPS VoxelESVIO::msckf)
