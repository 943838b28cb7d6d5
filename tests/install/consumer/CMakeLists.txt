cmake_minimum_required(VERSION 3.25)
# C too: the HDF5 dependency (found by CMake's FindHDF5) needs a C compiler at configure time.
project(esvio_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(VoxelESVIO 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE VoxelESVIO::core VoxelESVIO::io)
