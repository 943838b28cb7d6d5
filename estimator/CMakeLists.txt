# One library per module folder; a folder joins the build once it has a CMakeLists.txt.
foreach(module core io eval frontend msckf voxelmap pipeline)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt AND NOT "estimator/${module}" IN_LIST ESVIO_SKIP_MODULES)
    add_subdirectory(${module})
  endif()
endforeach()
