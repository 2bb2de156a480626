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
  list(FILTER EXG_UNIT_TESTS EXCLUDE REGEX "test_(sample_host|level|edit)\\.cpp$")
endif()
# The public header must compile as C99: a C translation unit uses the API.
add_library(exg_c99_api_user OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/unit/c99_api_user.c)
set_target_properties(exg_c99_api_user PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(exg_c99_api_user PRIVATE -Wall -Wextra -pedantic -Werror)
target_include_directories(exg_c99_api_user PRIVATE ${PROJECT_SOURCE_DIR}/sdk/include)
# The fuzz targets' C shim (enum arguments as raw bits), for the fuzz regression tests.
# The bundle schema one minor version ahead, for the forward-compatibility test.
set(EXG_NEXT_DIR ${CMAKE_BINARY_DIR}/generated/next)
add_custom_command(OUTPUT ${EXG_NEXT_DIR}/bundle_next_generated.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${EXG_NEXT_DIR}
  COMMAND ${CMAKE_COMMAND} -DIN=${PROJECT_SOURCE_DIR}/sdk/schema/bundle.fbs -DOUT=${EXG_NEXT_DIR}/bundle_next.fbs
          -P ${CMAKE_CURRENT_SOURCE_DIR}/data/next_schema.cmake
  COMMAND ${FLATC} --cpp --scoped-enums --gen-object-api -o ${EXG_NEXT_DIR} ${EXG_NEXT_DIR}/bundle_next.fbs
  DEPENDS ${PROJECT_SOURCE_DIR}/sdk/schema/bundle.fbs ${CMAKE_CURRENT_SOURCE_DIR}/data/next_schema.cmake
  COMMENT "flatc: bundle schema, next minor version (tests)" VERBATIM)
add_custom_target(exg_next_schema DEPENDS ${EXG_NEXT_DIR}/bundle_next_generated.h)

add_executable(exg_tests ${EXG_UNIT_TESTS} $<TARGET_OBJECTS:exg_c99_api_user> ${PROJECT_SOURCE_DIR}/tests/fuzz/c_api_shim.c)
target_include_directories(exg_tests SYSTEM PRIVATE ${DOCTEST_INCLUDE_DIR})
target_include_directories(exg_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(exg_tests SYSTEM PRIVATE ${EXG_NEXT_DIR} ${STB_INCLUDE_DIR} ${WEBP_INCLUDE_DIR})
add_dependencies(exg_tests exg_next_schema)
target_link_libraries(exg_tests PRIVATE exg_offline)
target_compile_definitions(exg_tests PRIVATE
  EXG_SHARED_DATA="${EXG_SHARED_DATA}"
  EXG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  EXG_CLI_PATH="$<TARGET_FILE:excellgen>")
exg_target_defaults(exg_tests)
add_dependencies(exg_tests excellgen)
# PlayCanvas's splat-transform for the interop tests (setup.sh installs it with npm into build/npm).
find_program(EXG_SPLAT_TRANSFORM_TOOL splat-transform PATHS ${PROJECT_SOURCE_DIR}/build/npm/node_modules/.bin NO_DEFAULT_PATH)
if(EXG_SPLAT_TRANSFORM_TOOL)
  target_compile_definitions(exg_tests PRIVATE EXG_SPLAT_TRANSFORM="${EXG_SPLAT_TRANSFORM_TOOL}")
else()
  target_compile_definitions(exg_tests PRIVATE EXG_SPLAT_TRANSFORM="")
endif()
if(TARGET sample_host)
  add_dependencies(exg_tests sample_host make_sample_level)
  target_link_libraries(exg_tests PRIVATE exg_sample_level)
  target_compile_definitions(exg_tests PRIVATE EXG_SAMPLE_HOST_PATH="$<TARGET_FILE:sample_host>"
                                               EXG_MAKE_LEVEL_PATH="$<TARGET_FILE:make_sample_level>")
endif()
if(EXG_TSAN)
  # ThreadSanitizer: what runs threads or is called from them (generation, the
  # C API, the renderer, the shared-bundle concurrency test); the rest of the
  # suite is single-threaded parsing and training, which the ASan tree covers.
  # Training, the plant-sized searches and the 1/2/4-thread C API sweep (3 min
  # here; the concurrency test runs the same calls from 4 threads at once) are
  # left to the Release and ASan trees. (doctest filters ignore case: "C API*"
  # would match every "c api" test.)
  set(EXG_TSAN_CASES "concurrency*,c api: context*,c api: bad*,C API: out-of-range*,vulkan*,patch: exact mode is identical*,patch: the exact search equals brute force on random*,patch: golden hash*,source balance*,gca network: generation is identical*,assemble*,kmeans: bit-identical*")
  add_test(NAME unit_tsan COMMAND exg_tests "--test-case=${EXG_TSAN_CASES}")
  set_tests_properties(unit_tsan PROPERTIES ENVIRONMENT
    "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp")
else()
  add_test(NAME unit COMMAND exg_tests)
endif()
# What a game links carries no tools or training code (nm over the static libraries).
add_test(NAME layering COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_runtime.sh ${PROJECT_SOURCE_DIR}
         $<TARGET_FILE:exg_runtime> $<TARGET_FILE:exg_reference> $<TARGET_FILE:exg_offline>)
if(EXG_WITH_VULKAN AND NOT EXG_SANITIZE AND NOT EXG_TSAN)
  # The layer is not built with the sanitizers: its run is the Release build's.
  add_test(NAME vulkan_validation COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/validation/run.sh $<TARGET_FILE:exg_tests>)
endif()

# Benchmarks are built with the tests but never run by ctest.
option(EXG_BUILD_BENCH "Build the benchmarks in tests/bench" ON)
file(GLOB EXG_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
if(NOT EXG_WITH_VULKAN)
  list(FILTER EXG_BENCH_SOURCES EXCLUDE REGEX "bench_vulkan\\.cpp$")
endif()
if(NOT EXG_BUILD_BENCH)
  set(EXG_BENCH_SOURCES)
endif()
foreach(src ${EXG_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE exg_offline)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE EXG_SHARED_DATA="${EXG_SHARED_DATA}")
  exg_target_defaults(${name})
endforeach()
