# Voxel map hot paths (selection, management, re-bucketing, lookups) against naive / std baselines.
esvio_bench(NAME bench_voxelmap SOURCES bench_voxelmap.cpp DEPS VoxelESVIO::voxelmap)
