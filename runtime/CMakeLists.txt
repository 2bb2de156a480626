# The library a game links. C++17 and the standard library only (plus, in later
# stages, flatbuffers and Vulkan headers): no Eigen, tinygltf, GLFW or glslang.
file(GLOB EXG_RUNTIME_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/gca/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scene/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/bundle/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/assemble/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/grid/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/patch/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/generate/*.cpp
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
target_include_directories(exg_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/sdk/include)
target_include_directories(exg_runtime SYSTEM PUBLIC ${EXG_GENERATED_DIR} ${FLATBUFFERS_INCLUDE_DIR})
target_compile_options(exg_runtime PRIVATE -fno-rtti)
exg_target_defaults(exg_runtime)
