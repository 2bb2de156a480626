# libFuzzer targets (clang only): configure a separate tree with
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DEXG_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
# and run them with tests/fuzz/run.sh (seed corpora come from the shared data).
foreach(name fuzz_ply fuzz_compressed_ply fuzz_splat fuzz_spz fuzz_gltf fuzz_sog fuzz_bundle fuzz_conditioning fuzz_c_api)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE exg_offline)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  exg_target_defaults(${name})
endforeach()
# The C API's enum parameters as plain integers, from C (see c_api_shim.c).
target_sources(fuzz_c_api PRIVATE c_api_shim.c)
# The sample host's glTF level loader (tinygltf + the excellgen volume extras).
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
find_path(NLOHMANN_JSON_INCLUDE_DIR nlohmann/json.hpp REQUIRED)
add_executable(fuzz_level fuzz_level.cpp ${PROJECT_SOURCE_DIR}/sample_host/level.cpp ${PROJECT_SOURCE_DIR}/sample_host/level_paths.cpp
               ${PROJECT_SOURCE_DIR}/sample_host/tinygltf_impl.cpp)
target_include_directories(fuzz_level PRIVATE ${PROJECT_SOURCE_DIR}/sample_host)
target_include_directories(fuzz_level SYSTEM PRIVATE ${TINYGLTF_INCLUDE_DIR} ${NLOHMANN_JSON_INCLUDE_DIR})
target_compile_definitions(fuzz_level PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)
target_link_options(fuzz_level PRIVATE -fsanitize=fuzzer)
exg_target_defaults(fuzz_level)
