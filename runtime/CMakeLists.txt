# The library a game links. C++17 and the standard library only (plus, in later
# stages, flatbuffers and Vulkan headers): no Eigen, tinygltf, GLFW or glslang.
file(GLOB EXG_RUNTIME_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp)
add_library(exg_runtime STATIC ${EXG_RUNTIME_SOURCES})
target_include_directories(exg_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(exg_runtime PRIVATE -fno-rtti)
exg_target_defaults(exg_runtime)
