# Voxel map (estimator/voxelmap): keys and hash, the map, the management filters and the
# selection, each against a brute-force reference.
esvio_test(NAME test_voxelmap SOURCES test_voxelmap.cpp DEPS VoxelESVIO::voxelmap)
