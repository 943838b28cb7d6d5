# End-to-end accuracy on a bundled scene: esvio_sim renders the scene's ground-truth feature
# tracks, esvio_run filters them, the eval library scores the trajectory. Runs the built tools.
esvio_test(NAME test_system
  SOURCES test_bundled_scenes.cpp
  DEPS VoxelESVIO::eval VoxelESVIO::io VoxelESVIO::simulation)
foreach(tool esvio_run esvio_sim)
  if(TARGET ${tool})
    add_dependencies(test_system ${tool})
  endif()
endforeach()
