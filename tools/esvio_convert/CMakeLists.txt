# esvio_convert: real recordings (Prophesee RAW, AEDAT 4.0, rpg text, DSEC h5 events; imu.csv or
# AEDAT IMU; TUM / ESIM ground truth; any calibration estimator/io reads) -> the dataset directory.
# Uses estimator/io only (never the simulator).
add_library(esvio_convert_lib STATIC converter.cpp)
target_link_libraries(esvio_convert_lib PUBLIC VoxelESVIO::io)
target_include_directories(esvio_convert_lib PUBLIC ${PROJECT_SOURCE_DIR})
esvio_warnings(esvio_convert_lib)
add_executable(esvio_convert main.cpp)
target_link_libraries(esvio_convert PRIVATE esvio_convert_lib esvio_tool_common)
esvio_warnings(esvio_convert)
install(TARGETS esvio_convert RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
