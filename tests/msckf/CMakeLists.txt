# MSCKF tests. The synthetic-world fixture uses the simulator's motion module.
esvio_test(NAME test_msckf
  SOURCES test_msckf_units.cpp test_msckf_system.cpp test_map_points.cpp test_msckf_faults.cpp
          test_fault_monitor.cpp
  DEPS VoxelESVIO::msckf VoxelESVIO::sim_motion)
# Initialisation (static / dynamic / auto), its own binary so that it builds and runs on its own.
esvio_test(NAME test_msckf_init
  SOURCES test_msckf_init.cpp
  DEPS VoxelESVIO::msckf VoxelESVIO::sim_motion VoxelESVIO::eval)
