esvio_bench(NAME bench_io SOURCES bench_dsec_h5.cpp DEPS VoxelESVIO::io)
# The event-camera readers on the real samples (../shared/data/events); LZ4/Zstd re-encode the
# AEDAT 4.0 sample for the other codecs.
esvio_bench(NAME bench_io_event_files SOURCES bench_event_files.cpp
  DEPS VoxelESVIO::io PkgConfig::LZ4 zstd::libzstd_shared)
# ROS1 bags: the message decoder and the whole reader on bags python3-rosbag writes (into the
# build folder, once).
esvio_bench(NAME bench_io_rosbag SOURCES bench_rosbag.cpp DEPS VoxelESVIO::io)
target_compile_definitions(bench_io_rosbag PRIVATE
  ESVIO_BENCH_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/bench_tmp")
