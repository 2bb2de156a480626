# The offline toolchain a studio runs: file readers, baker, trainer, CLI.
find_package(ZLIB REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_path(ZSTD_INCLUDE_DIR zstd.h REQUIRED)
find_library(ZSTD_LIBRARY zstd REQUIRED)
find_path(WEBP_INCLUDE_DIR webp/decode.h REQUIRED)  # SOG textures
find_library(WEBP_LIBRARY webp REQUIRED)
find_path(STB_INCLUDE_DIR stb/stb_image_write.h REQUIRED)
# glTF meshes (io/gltf_mesh.cpp compiles tinygltf with its nlohmann JSON parser).
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
find_path(NLOHMANN_JSON_INCLUDE_DIR nlohmann/json.hpp REQUIRED)

file(GLOB EXG_OFFLINE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/train/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/image/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/util/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/select/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/voxelize/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bake/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/eval/*.cpp)
add_library(exg_offline STATIC ${EXG_OFFLINE_SOURCES})
target_include_directories(exg_offline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(exg_offline SYSTEM PRIVATE ${ZSTD_INCLUDE_DIR} ${WEBP_INCLUDE_DIR} ${STB_INCLUDE_DIR}
  ${TINYGLTF_INCLUDE_DIR} ${NLOHMANN_JSON_INCLUDE_DIR})
target_link_libraries(exg_offline PUBLIC exg_reference exg_bundle_writer exg_runtime Threads::Threads PRIVATE ZLIB::ZLIB ${ZSTD_LIBRARY} ${WEBP_LIBRARY} Eigen3::Eigen)
exg_target_defaults(exg_offline)
# The tools (CLI, tests, benchmarks) link the Vulkan loader and hand its
# vkGetInstanceProcAddr to the runtime, which never links it itself.
if(EXG_WITH_VULKAN)
  find_package(Vulkan REQUIRED)
  target_link_libraries(exg_offline PUBLIC Vulkan::Vulkan)
endif()

file(GLOB EXG_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(excellgen ${EXG_CLI_SOURCES})
target_link_libraries(excellgen PRIVATE exg_offline)
exg_target_defaults(excellgen)
