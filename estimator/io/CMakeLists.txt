# Dataset I/O: several authors add readers here, so sources are globbed.
file(GLOB ESVIO_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

# The AEDAT 4.0 reader (aedat4.cpp): flatc generates the packets' C++ accessors and verifiers
# from the schemas here (the packages are found in the top-level CMakeLists.txt).

set(ESVIO_AEDAT4_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(ESVIO_AEDAT4_GENERATED "")
foreach(schema aedat4_ioheader aedat4_events aedat4_imu)
  set(out ${ESVIO_AEDAT4_GENERATED_DIR}/estimator/io/${schema}_generated.h)
  add_custom_command(OUTPUT ${out}
    COMMAND flatbuffers::flatc --cpp --scoped-enums -o ${ESVIO_AEDAT4_GENERATED_DIR}/estimator/io
            ${CMAKE_CURRENT_SOURCE_DIR}/${schema}.fbs
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${schema}.fbs flatbuffers::flatc
    COMMENT "flatc ${schema}.fbs")
  list(APPEND ESVIO_AEDAT4_GENERATED ${out})
endforeach()

esvio_library(NAME io
  SOURCES ${ESVIO_IO_SOURCES} ${ESVIO_AEDAT4_GENERATED}
  DEPS VoxelESVIO::core
  PRIVATE_DEPS yaml-cpp hdf5::hdf5 PkgConfig::LZ4 zstd::libzstd_shared EXPAT::EXPAT
               RosbagStorage::RosbagStorage)
# The generated headers are private to aedat4.cpp (not installed); flatbuffers itself is
# header-only for generated code and the verifier.
target_include_directories(esvio_io PRIVATE $<BUILD_INTERFACE:${ESVIO_AEDAT4_GENERATED_DIR}>)
