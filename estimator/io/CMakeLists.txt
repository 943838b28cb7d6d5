# Dataset I/O: several authors add readers here, so sources are globbed.
file(GLOB ESVIO_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
esvio_library(NAME io
  SOURCES ${ESVIO_IO_SOURCES}
  DEPS VoxelESVIO::core
  PRIVATE_DEPS yaml-cpp hdf5::hdf5)
