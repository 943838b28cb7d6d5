# nlohmann_json's imported target is found in tools/ (a sibling scope): find it here too.
find_package(nlohmann_json 3 REQUIRED)

esvio_test(NAME test_eval
  SOURCES test_association.cpp test_ate_alignment.cpp test_rpe.cpp test_real_data.cpp
          test_examples.cpp test_tool.cpp test_event_statistics.cpp
  DEPS VoxelESVIO::eval VoxelESVIO::io nlohmann_json::nlohmann_json)
# test_tool runs the built esvio_eval binary (ESVIO_EVAL_TOOL; without tools it skips).
if(TARGET esvio_eval)
  add_dependencies(test_eval esvio_eval)
  target_compile_definitions(test_eval PRIVATE ESVIO_EVAL_TOOL="$<TARGET_FILE:esvio_eval>")
endif()

# Regenerates the bundled example pair: esvio_make_eval_examples <repo>/examples
add_executable(esvio_make_eval_examples make_eval_examples.cpp)
target_include_directories(esvio_make_eval_examples PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(esvio_make_eval_examples PRIVATE VoxelESVIO::io)
esvio_warnings(esvio_make_eval_examples)
