add_library(relight_scene STATIC scene.cpp env_sampling.cpp builder.cpp load_json.cpp light_json.cpp load_obj.cpp
  load_gltf.cpp shapes.cpp raytracer.cpp shading.cpp albedo.cpp shot.cpp)
target_link_libraries(relight_scene PUBLIC relight_core PRIVATE embree TinyGLTF::TinyGLTF
  tinyobjloader::tinyobjloader nlohmann_json::nlohmann_json PkgConfig::OIIO)
