# Off-screen renderer of textured mesh scenes (OSMesa, OpenGL 3.3+ core profile, llvmpipe), used by
# the event simulator to produce linear intensity and depth images for a core::CameraModel. The
# scene YAML is read through estimator/io/yaml_strict.h (hence io).
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
# Debian 12 (libassimp-dev 5.2.5) ships a CMake config exporting the imported target assimp::assimp
# (it pulls in draco's config and links zlib/minizip).
find_package(assimp REQUIRED CONFIG)

esvio_library(NAME sim_render
  SOURCES gl_context.cpp model_loader.cpp scene.cpp renderer.cpp procedural_texture.cpp
          obj_writer.cpp clutter_scene.cpp
  DEPS VoxelESVIO::core ${OpenCV_LIBS}
  PRIVATE_DEPS VoxelESVIO::io PkgConfig::OSMESA assimp::assimp yaml-cpp)
