# The voxel map (paper Secs. "Voxel Map Management", "Voxel-based Point Selection", "Voxel-aware
# Point Management"): a spatial index of map points, independent of the filter.
esvio_library(NAME voxelmap
  SOURCES voxel_map.cpp point_selector.cpp point_manager.cpp
  DEPS Eigen3::Eigen absl::flat_hash_map absl::inlined_vector)
