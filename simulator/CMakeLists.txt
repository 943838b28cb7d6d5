# The simulator links only estimator/core-level types, never the estimator's filter.
foreach(module render motion events sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND NOT "simulator/${module}" IN_LIST ESVIO_SKIP_MODULES)
    add_subdirectory(${module})
  endif()
endforeach()
