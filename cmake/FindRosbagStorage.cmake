# Debian's librosbag-storage-dev (ROS1 bags without a ROS installation): its own CMake config
# is catkin's and pulls the catkin machinery, and its pkg-config file names a pluginlib.pc that
# Debian does not ship, so the headers and libraries are found here. Its headers include
# pluginlib and class_loader, which Debian installs in ament's nested layout
# (/usr/include/<pkg>/<pkg>/...), hence the extra include folders.
# Defines RosbagStorage::RosbagStorage.
find_path(RosbagStorage_INCLUDE_DIR rosbag/bag.h)
find_library(RosbagStorage_LIBRARY rosbag_storage)
set(_rosbag_libs "")
foreach(lib roscpp_serialization rostime cpp_common console_bridge boost_filesystem)
  find_library(RosbagStorage_${lib}_LIBRARY ${lib})
  list(APPEND _rosbag_libs ${RosbagStorage_${lib}_LIBRARY})
endforeach()
set(_rosbag_includes ${RosbagStorage_INCLUDE_DIR})
foreach(pkg pluginlib class_loader rcpputils rcutils ament_index_cpp)
  find_path(RosbagStorage_${pkg}_DIR NAMES ${pkg} PATHS /usr/include/${pkg} NO_DEFAULT_PATH)
  if(RosbagStorage_${pkg}_DIR)
    list(APPEND _rosbag_includes ${RosbagStorage_${pkg}_DIR})
  endif()
endforeach()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(RosbagStorage
  REQUIRED_VARS RosbagStorage_LIBRARY RosbagStorage_INCLUDE_DIR RosbagStorage_pluginlib_DIR
                RosbagStorage_roscpp_serialization_LIBRARY RosbagStorage_rostime_LIBRARY)
if(RosbagStorage_FOUND AND NOT TARGET RosbagStorage::RosbagStorage)
  add_library(RosbagStorage::RosbagStorage INTERFACE IMPORTED)
  set_target_properties(RosbagStorage::RosbagStorage PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "${_rosbag_includes}"
    INTERFACE_LINK_LIBRARIES "${RosbagStorage_LIBRARY};${_rosbag_libs}")
endif()
