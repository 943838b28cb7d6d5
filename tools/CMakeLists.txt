# Command-line programs. Each tool has its own folder tools/<name>/ with a CMakeLists.txt.
# Every tool lands in <build>/bin (tests find them there through ESVIO_TOOLS_DIR).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
file(GLOB ESVIO_TOOL_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${ESVIO_TOOL_DIRS})
  get_filename_component(dir_name ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT "tools/${dir_name}" IN_LIST ESVIO_SKIP_MODULES)
    add_subdirectory(${dir})
  endif()
endforeach()
