# The library a game links. C++17 and the standard library only (plus, in later
# stages, flatbuffers and Vulkan headers): no Eigen, tinygltf, GLFW or glslang.
file(GLOB EXG_RUNTIME_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/lod/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bundle/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/grid/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/generate/gca/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/generate/patch/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/generate/assemble/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/generate/tiles/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/generate/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/api/*.cpp)

# The bundle schema (sdk/schema) compiled by flatc into a header both the baker
# (writer) and the runtime loader (reader, verifier) include.
find_program(FLATC flatc REQUIRED)
find_path(FLATBUFFERS_INCLUDE_DIR flatbuffers/flatbuffers.h REQUIRED)
set(EXG_SCHEMA ${PROJECT_SOURCE_DIR}/sdk/schema/bundle.fbs)
set(EXG_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${EXG_GENERATED_DIR}/bundle_generated.h
  COMMAND ${FLATC} --cpp --scoped-enums --gen-object-api -o ${EXG_GENERATED_DIR} ${EXG_SCHEMA}
  DEPENDS ${EXG_SCHEMA}
  COMMENT "flatc: bundle schema")
add_custom_target(exg_schema DEPENDS ${EXG_GENERATED_DIR}/bundle_generated.h)

add_library(exg_runtime STATIC ${EXG_RUNTIME_SOURCES})
add_dependencies(exg_runtime exg_schema)
# Installed as libexcellgen.a (target excellgen::runtime, sdk/cmake/install.cmake):
# only the public headers go with it; the internal ones serve this build tree.
set_target_properties(exg_runtime PROPERTIES OUTPUT_NAME excellgen EXPORT_NAME runtime
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(exg_runtime PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                           $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk/include> $<INSTALL_INTERFACE:include>)
target_include_directories(exg_runtime SYSTEM PUBLIC $<BUILD_INTERFACE:${EXG_GENERATED_DIR}>
                           $<BUILD_INTERFACE:${FLATBUFFERS_INCLUDE_DIR}>)
target_compile_definitions(exg_runtime PRIVATE EXG_BUILDING_LIBRARY)
target_compile_options(exg_runtime PRIVATE -fno-rtti)
exg_target_defaults(exg_runtime)

# The Vulkan splat renderer: GLSL compiled to SPIR-V at build time and embedded.
if(EXG_WITH_VULKAN)
  set(EXG_SHADER_DIR ${PROJECT_SOURCE_DIR}/shaders)
  set(EXG_SPIRV_DIR ${CMAKE_BINARY_DIR}/generated/spirv)
  set(EXG_SPIRV_FILES)
  foreach(src splat_preprocess.comp splat.vert splat.frag)
    string(REPLACE "." "_" stem ${src})
    set(spv ${EXG_SPIRV_DIR}/spv_${stem}.spv)
    add_custom_command(OUTPUT ${spv}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${EXG_SPIRV_DIR}
      COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.0 -I${EXG_SHADER_DIR} -o ${spv} ${EXG_SHADER_DIR}/${src}
      DEPENDS ${EXG_SHADER_DIR}/${src} ${EXG_SHADER_DIR}/splat_bindings.h
      COMMENT "glslang: ${src}" VERBATIM)
    list(APPEND EXG_SPIRV_FILES ${spv})
  endforeach()
  string(REPLACE ";" "|" EXG_SPIRV_LIST "${EXG_SPIRV_FILES}")
  add_custom_command(OUTPUT ${EXG_SPIRV_DIR}/spirv_embedded.cpp
    COMMAND ${CMAKE_COMMAND} -DOUT=${EXG_SPIRV_DIR}/spirv_embedded.cpp -DINPUTS=${EXG_SPIRV_LIST}
            -P ${EXG_SHADER_DIR}/embed_spirv.cmake
    DEPENDS ${EXG_SPIRV_FILES} ${EXG_SHADER_DIR}/embed_spirv.cmake
    COMMENT "embedding SPIR-V" VERBATIM)
  file(GLOB EXG_VULKAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/vulkan/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/api/vulkan/*.cpp)
  target_sources(exg_runtime PRIVATE ${EXG_VULKAN_SOURCES} ${EXG_SPIRV_DIR}/spirv_embedded.cpp)
  target_include_directories(exg_runtime SYSTEM PUBLIC $<BUILD_INTERFACE:${EXG_VULKAN_INCLUDE_DIR}>)
  target_include_directories(exg_runtime PRIVATE ${EXG_SHADER_DIR})
  # Every Vulkan call goes through the renderer's own dispatch table.
  target_compile_definitions(exg_runtime PUBLIC EXG_WITH_VULKAN=1 PRIVATE VK_NO_PROTOTYPES)
endif()

# The bundle writer (the format's other half, next to its reader): the baker and
# the tests link it, a game does not.
file(GLOB EXG_BUNDLE_WRITER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bundle/write/*.cpp)
add_library(exg_bundle_writer STATIC ${EXG_BUNDLE_WRITER_SOURCES})
target_link_libraries(exg_bundle_writer PUBLIC exg_runtime)
target_compile_options(exg_bundle_writer PRIVATE -fno-rtti)
exg_target_defaults(exg_bundle_writer)

# The shared runtime (libexcellgen.so.MAJOR.MINOR, hidden visibility: the
# EXG_API calls are its whole ABI), from the same objects as the static one.
if(EXG_BUILD_SHARED)
  add_library(exg_runtime_shared SHARED $<TARGET_OBJECTS:exg_runtime>)
  set_target_properties(exg_runtime_shared PROPERTIES OUTPUT_NAME excellgen EXPORT_NAME runtime_shared
                        VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
                        LINKER_LANGUAGE CXX)
  target_include_directories(exg_runtime_shared INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sdk/include>
                             $<INSTALL_INTERFACE:include>)
  target_link_libraries(exg_runtime_shared PRIVATE Threads::Threads)
  target_link_options(exg_runtime_shared PRIVATE -Wl,--no-undefined
                      -Wl,--version-script=${PROJECT_SOURCE_DIR}/sdk/cmake/excellgen.map)
  set_property(TARGET exg_runtime_shared APPEND PROPERTY LINK_DEPENDS ${PROJECT_SOURCE_DIR}/sdk/cmake/excellgen.map)
endif()

# What a host links: the library, with only the public SDK headers (sdk/include)
# on its include path, so hosts cannot reach into the runtime's internals.
add_library(exg_runtime_c INTERFACE)
target_link_libraries(exg_runtime_c INTERFACE $<LINK_ONLY:exg_runtime>)
target_include_directories(exg_runtime_c INTERFACE ${PROJECT_SOURCE_DIR}/sdk/include)
if(EXG_WITH_VULKAN)
  target_include_directories(exg_runtime_c SYSTEM INTERFACE ${EXG_VULKAN_INCLUDE_DIR})
endif()
