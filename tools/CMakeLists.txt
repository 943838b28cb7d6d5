# Command-line programs. Each tool has its own folder tools/<name>/ with a CMakeLists.txt.
# Every tool lands in <build>/bin (tests find them there through ESVIO_TOOLS_DIR).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
esvio_add_subdirectories(tools)
