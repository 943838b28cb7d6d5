# End-to-end accuracy on a bundled scene: esvio_sim renders the scene's ground-truth feature
# tracks, esvio_run filters them, the eval library scores the trajectory; and the one error
# format of every tool (test_tool_errors.cpp). Runs the built tools.
find_package(nlohmann_json 3 REQUIRED)  # test_noise_report reads the tool's JSON
esvio_test(NAME test_system
  SOURCES test_bundled_scenes.cpp test_tool_errors.cpp test_noise_report.cpp
  DEPS VoxelESVIO::eval VoxelESVIO::io VoxelESVIO::simulation nlohmann_json::nlohmann_json)
foreach(tool esvio_run esvio_sim esvio_eval esvio_track_report esvio_sweep esvio_noise
    esvio_fidelity_report esvio_make_textures esvio_noise_report)
  if(TARGET ${tool})
    add_dependencies(test_system ${tool})
  endif()
endforeach()
