find_path(DOCTEST_INCLUDE_DIR doctest/doctest.h REQUIRED)

# The real data the data-driven tests and benchmarks read (the plant capture,
# the meshes): next to the checkout by default, as on the CI machine.
# sdk/scripts/find_shared_data.sh also finds it next to the repository a scratch clone came from.
execute_process(COMMAND bash "${PROJECT_SOURCE_DIR}/sdk/scripts/find_shared_data.sh"
                OUTPUT_VARIABLE EXG_FOUND_SHARED_DATA OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT EXG_FOUND_SHARED_DATA)
  set(EXG_FOUND_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data")
endif()
set(EXG_SHARED_DATA "${EXG_FOUND_SHARED_DATA}" CACHE PATH "the shared data folder (exemplars/, meshes/)")
if(NOT EXISTS "${EXG_SHARED_DATA}/exemplars/plant/plant.splat")
  message(WARNING "excellgen: no shared data at ${EXG_SHARED_DATA} (exemplars/plant/plant.splat missing): "
                  "the data-driven tests will fail; configure with -DEXG_SHARED_DATA=/path/to/shared/data")
endif()

file(GLOB EXG_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
if(NOT EXG_WITH_VULKAN)
  list(FILTER EXG_UNIT_TESTS EXCLUDE REGEX "test_vulkan_(renderer|api|c_api|cli|depth_sort)\\.cpp$")
endif()
if(NOT TARGET sample_host)
  list(FILTER EXG_UNIT_TESTS EXCLUDE REGEX "test_(sample_host|level)\\.cpp$")
endif()
# The public header must compile as C99: a C translation unit uses the API.
add_library(exg_c99_api_user OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/unit/c99_api_user.c)
set_target_properties(exg_c99_api_user PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(exg_c99_api_user PRIVATE -Wall -Wextra -pedantic -Werror)
target_include_directories(exg_c99_api_user PRIVATE ${PROJECT_SOURCE_DIR}/sdk/include)
# The fuzz targets' C shim (enum arguments as raw bits), for the fuzz regression tests.
add_executable(exg_tests ${EXG_UNIT_TESTS} $<TARGET_OBJECTS:exg_c99_api_user> ${PROJECT_SOURCE_DIR}/tests/fuzz/c_api_shim.c)
target_include_directories(exg_tests SYSTEM PRIVATE ${DOCTEST_INCLUDE_DIR})
target_include_directories(exg_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(exg_tests PRIVATE exg_offline)
target_compile_definitions(exg_tests PRIVATE
  EXG_SHARED_DATA="${EXG_SHARED_DATA}"
  EXG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  EXG_CLI_PATH="$<TARGET_FILE:excellgen>")
exg_target_defaults(exg_tests)
add_dependencies(exg_tests excellgen)
if(TARGET sample_host)
  add_dependencies(exg_tests sample_host make_sample_level)
  target_link_libraries(exg_tests PRIVATE exg_sample_level)
  target_compile_definitions(exg_tests PRIVATE EXG_SAMPLE_HOST_PATH="$<TARGET_FILE:sample_host>"
                                               EXG_MAKE_LEVEL_PATH="$<TARGET_FILE:make_sample_level>")
endif()
add_test(NAME unit COMMAND exg_tests)
if(EXG_WITH_VULKAN AND NOT EXG_SANITIZE)
  # The layer is not built with the sanitizers: its run is the Release build's.
  add_test(NAME vulkan_validation COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/validation/run.sh $<TARGET_FILE:exg_tests>)
endif()

# Benchmarks are built with the tests but never run by ctest.
file(GLOB EXG_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
if(NOT EXG_WITH_VULKAN)
  list(FILTER EXG_BENCH_SOURCES EXCLUDE REGEX "bench_vulkan\\.cpp$")
endif()
foreach(src ${EXG_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE exg_offline)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE EXG_SHARED_DATA="${EXG_SHARED_DATA}")
  exg_target_defaults(${name})
endforeach()
