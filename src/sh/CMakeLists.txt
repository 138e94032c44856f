# Spherical harmonics: basis, projection, rotation, windowing, irradiance (issue 27, items 1–2).
add_library(relight_sh STATIC sh.cpp irradiance.cpp known_envs.cpp)
target_link_libraries(relight_sh PUBLIC relight_core Eigen3::Eigen)
