# Several authors add reader tests here, so sources are globbed.
file(GLOB ESVIO_IO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
esvio_test(NAME test_io SOURCES ${ESVIO_IO_TESTS} DEPS VoxelESVIO::io hdf5::hdf5)
