cmake_minimum_required(VERSION 3.25)
project(VoxelESVIO VERSION 0.1.0 LANGUAGES C CXX)

# Reference implementation of Voxel-ESVIO (event-based stereo VIO with a voxel map) and the
# simulator that tests it. See README.md and docs/ARCHITECTURE.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ESVIO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ESVIO_BUILD_BENCH "Build the Google Benchmark binaries" ON)
option(ESVIO_BUILD_TOOLS "Build the command-line tools" ON)
# Developer aid: folders to leave out of the build, e.g. "estimator/msckf;tests/msckf".
set(ESVIO_SKIP_MODULES "" CACHE STRING "Module folders to leave out of the build")
option(ESVIO_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

if(ESVIO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer targets for the text readers (tests/fuzz): Debian's clang, e.g.
#   cmake -S . -B build/fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DESVIO_FUZZ=ON
# Everything is built with the fuzzer's coverage instrumentation and ASan + UBSan; only the
# fuzz_* binaries link the fuzzer's main. The default build needs none of it.
option(ESVIO_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(ESVIO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "ESVIO_FUZZ=ON needs clang: -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video calib3d)
find_package(Threads REQUIRED)
find_package(absl REQUIRED)  # flat_hash_map for the voxel map (estimator/voxelmap)
# The AEDAT 4.0 reader (estimator/io/aedat4): LZ4 and Zstd packet bodies, flatbuffer packets
# (flatc generates their accessors and verifiers from estimator/io/*.fbs; flatbuffers itself is
# header-only here), the XML stream description (expat). Debian 12 ships no CMake package for
# liblz4: pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
find_package(zstd REQUIRED CONFIG)
find_package(FlatBuffers REQUIRED CONFIG)
find_package(EXPAT REQUIRED)
if(NOT TARGET flatbuffers::flatc)
  message(FATAL_ERROR "flatc not found: apt-get install flatbuffers-compiler")
endif()
# ROS1 bags (estimator/io/rosbag_reader): Debian's librosbag-storage-dev, found by
# cmake/FindRosbagStorage.cmake.
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(RosbagStorage REQUIRED)

# Warnings on for our own targets only (third-party headers are SYSTEM includes).
function(esvio_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

# esvio_library(NAME <name> SOURCES ... DEPS ...): one library per module folder, installed and
# exported as VoxelESVIO::<name>. Headers are included as "estimator/<module>/<file>.h".
set(ESVIO_EXPORTED_TARGETS "" CACHE INTERNAL "")
function(esvio_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(esvio_${ARG_NAME} ${ARG_SOURCES})
  add_library(VoxelESVIO::${ARG_NAME} ALIAS esvio_${ARG_NAME})
  set_target_properties(esvio_${ARG_NAME} PROPERTIES EXPORT_NAME ${ARG_NAME} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(esvio_${ARG_NAME} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/voxel_esvio>)
  target_link_libraries(esvio_${ARG_NAME} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  esvio_warnings(esvio_${ARG_NAME})
  set(ESVIO_EXPORTED_TARGETS ${ESVIO_EXPORTED_TARGETS} esvio_${ARG_NAME} CACHE INTERNAL "")
endfunction()

# Adds every subfolder of the current folder that has a CMakeLists.txt (a module joins the build
# by having one), except those listed in ESVIO_SKIP_MODULES as "<prefix>/<name>".
function(esvio_add_subdirectories prefix)
  file(GLOB children LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
  foreach(dir ${children})
    get_filename_component(name ${dir} NAME)
    if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt
       AND NOT "${prefix}/${name}" IN_LIST ESVIO_SKIP_MODULES)
      add_subdirectory(${dir})
    endif()
  endforeach()
endfunction()

add_subdirectory(estimator)
if(EXISTS ${PROJECT_SOURCE_DIR}/simulator/CMakeLists.txt)
  add_subdirectory(simulator)
endif()
if(ESVIO_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(ESVIO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(ESVIO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# ---- install / export: find_package(VoxelESVIO) from another project ----
install(TARGETS ${ESVIO_EXPORTED_TARGETS} EXPORT VoxelESVIOTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# *_internal.h: private to their module's sources (e.g. estimator/io/h5_internal.h needs hdf5.h).
install(DIRECTORY estimator simulator DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/voxel_esvio
  FILES_MATCHING PATTERN "*.h" PATTERN "*_internal.h" EXCLUDE)
install(EXPORT VoxelESVIOTargets NAMESPACE VoxelESVIO::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/VoxelESVIO)
configure_package_config_file(cmake/VoxelESVIOConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/VoxelESVIOConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/VoxelESVIO)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/VoxelESVIOConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/VoxelESVIOConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/VoxelESVIOConfigVersion.cmake cmake/FindRosbagStorage.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/VoxelESVIO)
