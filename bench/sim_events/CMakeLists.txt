esvio_bench(NAME bench_sim_events SOURCES bench_sim_events.cpp
  DEPS VoxelESVIO::simulation VoxelESVIO::sim_events esvio_tool_common)
