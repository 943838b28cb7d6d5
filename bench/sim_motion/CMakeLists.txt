esvio_bench(NAME bench_sim_motion
  SOURCES bench_sim_motion.cpp
  DEPS VoxelESVIO::sim_motion)
