# esvio_bench(NAME <name> SOURCES ... DEPS ...): one Google Benchmark binary per hot path.
function(esvio_bench)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} benchmark::benchmark benchmark::benchmark_main)
  target_include_directories(${ARG_NAME} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${ARG_NAME} PRIVATE ESVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  esvio_warnings(${ARG_NAME})
endfunction()

esvio_add_subdirectories(bench)
