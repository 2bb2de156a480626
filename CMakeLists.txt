cmake_minimum_required(VERSION 3.22)
# The release version is written once, in the public version header.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/sdk/include/excellgen/excellgen_version.h EXG_VERSION_LINES
     REGEX "^#define EXG_VERSION_(MAJOR|MINOR|PATCH) ")
foreach(part MAJOR MINOR PATCH)
  string(REGEX REPLACE ".*EXG_VERSION_${part} ([0-9]+).*" "\\1" EXG_VERSION_${part} "${EXG_VERSION_LINES}")
endforeach()
project(excellgen VERSION ${EXG_VERSION_MAJOR}.${EXG_VERSION_MINOR}.${EXG_VERSION_PATCH} LANGUAGES C CXX)

option(EXG_BUILD_OFFLINE "Build the offline toolchain and the excellgen CLI" ON)
option(EXG_BUILD_TESTS "Build the doctest suite and benchmarks" ON)
option(EXG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EXG_TSAN "Build with ThreadSanitizer (the concurrency suite; not with EXG_SANITIZE)" OFF)
option(EXG_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; implies the sanitizers)" OFF)
option(EXG_BUILD_SHARED "Also build (and install) the runtime as a shared library, libexcellgen.so" OFF)

# The Vulkan splat renderer needs the Vulkan headers (the runtime never links
# libvulkan) and glslangValidator; on by default when both are found.
find_path(EXG_VULKAN_INCLUDE_DIR vulkan/vulkan.h)
find_program(GLSLANG_VALIDATOR glslangValidator)
if(EXG_VULKAN_INCLUDE_DIR AND GLSLANG_VALIDATOR)
  set(EXG_VULKAN_DEFAULT ON)
else()
  set(EXG_VULKAN_DEFAULT OFF)
endif()
option(EXG_WITH_VULKAN "Build the Vulkan splat renderer" ${EXG_VULKAN_DEFAULT})
if(EXG_WITH_VULKAN AND NOT (EXG_VULKAN_INCLUDE_DIR AND GLSLANG_VALIDATOR))
  message(FATAL_ERROR "EXG_WITH_VULKAN needs vulkan/vulkan.h (libvulkan-dev) and glslangValidator (glslang-tools)")
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Warnings are errors for the project's own code (applied per target, not to
# third-party headers, which are included as SYSTEM).
set(EXG_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Werror)
# No contraction into FMA: results must be bit-identical between builds and
# between scalar and vector paths (determinism).
add_compile_options(-ffp-contract=off)

if(EXG_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "EXG_FUZZ needs clang (CC=clang CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  set(EXG_SANITIZE ON)
endif()

if(EXG_SANITIZE)
  # vptr checks need RTTI everywhere; the runtime is built without it (as games
  # build it), so that one UBSan check is off.
  # -O1: the sanitizer suite runs the same searches and trainings as Release; at
  # -O0 they take ten times longer for no extra checking.
  add_compile_options(-O1 -fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(EXG_TSAN)
  if(EXG_SANITIZE)
    message(FATAL_ERROR "EXG_TSAN and EXG_SANITIZE (ASan) cannot be combined: use separate build trees")
  endif()
  add_compile_options(-O1 -g -fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

function(exg_target_defaults target)
  target_compile_options(${target} PRIVATE ${EXG_WARNINGS})
endfunction()

find_package(Threads REQUIRED)

add_subdirectory(runtime)
add_subdirectory(offline/reference)
if(EXG_BUILD_OFFLINE)
  add_subdirectory(offline)
endif()
option(EXG_BUILD_SAMPLE "Build the sample host (needs the Vulkan renderer)" ${EXG_WITH_VULKAN})
if(EXG_BUILD_SAMPLE AND EXG_WITH_VULKAN AND NOT EXG_FUZZ)
  add_subdirectory(sample_host)
endif()
if(EXG_BUILD_TESTS AND EXG_BUILD_OFFLINE)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EXG_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
include(sdk/cmake/install.cmake)
