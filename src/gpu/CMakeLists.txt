# Shaders compile to SPIR-V at build time (a shader error fails the build), with dependency
# tracking of their includes, and are embedded into the library. src/ is on their include path
# for the headers written in the common subset of C++ and GLSL (core/cpu_gpu.h).
set(shader_dir ${PROJECT_SOURCE_DIR}/shaders)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/spirv)
file(MAKE_DIRECTORY ${gen_dir})
set(headers)
# Compute shaders embed as k<Name>Spv; other stages as k<Name><Stage>Spv (shadow.vert: kShadowVertSpv).
# FILE:variant compiles FILE again with -DRELIGHT_<VARIANT> as k<Name><Variant>Spv (rows.comp:texel:
# kRowsTexelSpv, the texel-buffer variant for CPU devices).
foreach(entry haar_forward.comp rows.comp rows.comp:texel rows_tiles.comp probes.comp direct.comp direct.comp:texel composite.comp
        composite.comp:texel sum.comp sum.comp:texel refine.comp stream.comp stream.comp:texel
        env_prt.comp env_prt.comp:texel env_cpca.comp env_cpca.comp:texel shadow.vert)
  string(REPLACE ":" ";" entry_parts ${entry})
  list(GET entry_parts 0 file)
  set(defines)
  set(src ${shader_dir}/${file})
  string(REGEX REPLACE "\\.comp$" "" name ${file})
  string(REPLACE "." "_" name ${name})
  list(LENGTH entry_parts entry_n)
  if(entry_n GREATER 1)
    list(GET entry_parts 1 variant)
    string(TOUPPER ${variant} variant_upper)
    set(defines -DRELIGHT_${variant_upper})
    string(APPEND name "_${variant}")
  endif()
  set(spv ${gen_dir}/${name}.spv)
  string(REPLACE "_" ";" parts ${name})
  set(cname "k")
  foreach(p ${parts})
    string(SUBSTRING ${p} 0 1 first)
    string(TOUPPER ${first} first)
    string(SUBSTRING ${p} 1 -1 rest)
    string(APPEND cname "${first}${rest}")
  endforeach()
  string(APPEND cname "Spv")
  add_custom_command(OUTPUT ${spv}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -I${shader_dir} -I${PROJECT_SOURCE_DIR}/src ${defines}
            --depfile ${spv}.d ${src} -o ${spv}
    DEPENDS ${src} DEPFILE ${spv}.d
    COMMENT "glslang ${entry}")
  add_custom_command(OUTPUT ${spv}.h
    COMMAND ${CMAKE_COMMAND} -DINPUT=${spv} -DOUTPUT=${spv}.h -DNAME=${cname}
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_spirv.cmake
    DEPENDS ${spv} ${PROJECT_SOURCE_DIR}/cmake/embed_spirv.cmake)
  list(APPEND headers ${spv}.h)
endforeach()
add_custom_target(relight_shaders DEPENDS ${headers})

add_library(relight_gpu STATIC vulkan.cpp transfer_gpu.cpp bvh.cpp relighter_gpu.cpp light_cache.cpp shadow_maps.cpp
  display_gpu.cpp env_gpu.cpp)
add_dependencies(relight_gpu relight_shaders)
target_include_directories(relight_gpu PRIVATE ${gen_dir} ${shader_dir})
target_link_libraries(relight_gpu PUBLIC relight_transfer Vulkan::Vulkan relight_warnings)
target_compile_definitions(relight_gpu PRIVATE RELIGHT_GPU_INTERNAL=1)
target_link_libraries(relight_gpu PRIVATE TBB::tbb glslang::glslang glslang::SPIRV
  glslang::glslang-default-resource-limits)
# For Vec3 and the transfer's plain data only: the GPU library never calls into Embree.
target_include_directories(relight_gpu PUBLIC ${PROJECT_SOURCE_DIR}/src)
