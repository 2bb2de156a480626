# The sample game-style host: a glTF level whose volumes generate scenery at load
# time, drawn with the level's opaque meshes. Talks to the runtime only through
# sdk/include (the C API); uses tinygltf, GLFW and the Vulkan loader itself.
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
find_path(NLOHMANN_JSON_INCLUDE_DIR nlohmann/json.hpp REQUIRED)
find_path(STB_INCLUDE_DIR stb/stb_image_write.h REQUIRED)
find_package(Vulkan REQUIRED)
find_package(glfw3 QUIET)

set(EXG_HOST_SPIRV_DIR ${CMAKE_BINARY_DIR}/generated/host_spirv)
set(EXG_HOST_SPIRV)
foreach(src mesh.vert mesh.frag)
  string(REPLACE "." "_" stem ${src})
  set(spv ${EXG_HOST_SPIRV_DIR}/spv_${stem}.spv)
  add_custom_command(OUTPUT ${spv}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${EXG_HOST_SPIRV_DIR}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.0 -o ${spv} ${PROJECT_SOURCE_DIR}/shaders/${src}
    DEPENDS ${PROJECT_SOURCE_DIR}/shaders/${src} COMMENT "glslang: ${src}" VERBATIM)
  list(APPEND EXG_HOST_SPIRV ${spv})
endforeach()
string(REPLACE ";" "|" EXG_HOST_SPIRV_LIST "${EXG_HOST_SPIRV}")
add_custom_command(OUTPUT ${EXG_HOST_SPIRV_DIR}/host_spirv.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${EXG_HOST_SPIRV_DIR}/host_spirv.cpp -DINPUTS=${EXG_HOST_SPIRV_LIST}
          -P ${PROJECT_SOURCE_DIR}/shaders/embed_spirv.cmake
  DEPENDS ${EXG_HOST_SPIRV} ${PROJECT_SOURCE_DIR}/shaders/embed_spirv.cmake VERBATIM)

add_library(exg_sample_level STATIC level.cpp level_paths.cpp level_save.cpp edit.cpp)
target_include_directories(exg_sample_level PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/sdk/include)
# Levels carry no images the host needs: tinygltf without its stb image code.
target_compile_definitions(exg_sample_level PUBLIC TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)
target_include_directories(exg_sample_level SYSTEM PRIVATE ${TINYGLTF_INCLUDE_DIR} ${NLOHMANN_JSON_INCLUDE_DIR})
exg_target_defaults(exg_sample_level)

set(EXG_HOST_SOURCES main.cpp generation.cpp edit_session.cpp streaming.cpp level_streams.cpp mesh_pass.cpp screenshot.cpp tinygltf_impl.cpp ${EXG_HOST_SPIRV_DIR}/host_spirv.cpp)
if(glfw3_FOUND AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/window.cpp)
  list(APPEND EXG_HOST_SOURCES window.cpp)
  set(EXG_HOST_WINDOW ON)
else()
  list(APPEND EXG_HOST_SOURCES window_missing.cpp)
  set(EXG_HOST_WINDOW OFF)
endif()
add_executable(sample_host ${EXG_HOST_SOURCES})
target_include_directories(sample_host SYSTEM PRIVATE ${TINYGLTF_INCLUDE_DIR} ${NLOHMANN_JSON_INCLUDE_DIR})
# Only the public SDK headers: the runtime library is linked, its internals are not included.
target_include_directories(sample_host PRIVATE ${PROJECT_SOURCE_DIR}/sdk/include)
target_include_directories(sample_host SYSTEM PRIVATE ${STB_INCLUDE_DIR})
target_link_libraries(sample_host PRIVATE exg_runtime_c exg_headless_c exg_sample_level Vulkan::Vulkan Threads::Threads)
if(EXG_HOST_WINDOW)
  target_link_libraries(sample_host PRIVATE glfw)
  target_compile_definitions(sample_host PRIVATE EXG_HOST_WITH_WINDOW=1)
endif()
exg_target_defaults(sample_host)

add_executable(make_sample_level make_sample_level.cpp tinygltf_impl.cpp)
target_include_directories(make_sample_level SYSTEM PRIVATE ${TINYGLTF_INCLUDE_DIR} ${NLOHMANN_JSON_INCLUDE_DIR})
target_link_libraries(make_sample_level PRIVATE exg_sample_level)
exg_target_defaults(make_sample_level)
