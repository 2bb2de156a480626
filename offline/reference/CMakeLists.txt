# What checks the runtime rather than ships in it: the CPU reference rasterizer
# (the images' oracle) with its orbit views and SH evaluation, the headless
# Vulkan host (own device, offscreen target; C API in excellgen_headless.h) and
# generation diagnostics. Linked by the offline tools, the tests, the benchmarks
# and the sample host's screenshot mode; a game links exg_runtime alone.
file(GLOB EXG_REFERENCE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/raster/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/diagnostics/*.cpp)
if(EXG_WITH_VULKAN)
  file(GLOB EXG_HEADLESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/headless/*.cpp)
  list(APPEND EXG_REFERENCE_SOURCES ${EXG_HEADLESS_SOURCES})
endif()
add_library(exg_reference STATIC ${EXG_REFERENCE_SOURCES})
# Installed as libexcellgen_tools.a (excellgen::tools; excellgen::headless adds Vulkan).
set_target_properties(exg_reference PROPERTIES OUTPUT_NAME excellgen_tools EXPORT_NAME tools)
target_include_directories(exg_reference PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/offline>)
target_link_libraries(exg_reference PUBLIC exg_runtime)
if(EXG_WITH_VULKAN)
  # Vulkan calls go through the runtime's dispatch table, as in the renderer.
  target_compile_definitions(exg_reference PRIVATE VK_NO_PROTOTYPES)
endif()
target_compile_options(exg_reference PRIVATE -fno-rtti)
exg_target_defaults(exg_reference)

# The headless host for a host that uses only the public headers (the sample host).
add_library(exg_headless_c INTERFACE)
target_link_libraries(exg_headless_c INTERFACE $<LINK_ONLY:exg_reference> exg_runtime_c)
