# libFuzzer targets (clang only): configure a separate tree with
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DEXG_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
# and run them with tests/fuzz/run.sh (seed corpora come from the shared data).
foreach(name fuzz_ply fuzz_compressed_ply fuzz_splat fuzz_spz fuzz_bundle fuzz_conditioning fuzz_c_api)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE exg_offline)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  exg_target_defaults(${name})
endforeach()
# The C API's enum parameters as plain integers, from C (see c_api_shim.c).
target_sources(fuzz_c_api PRIVATE c_api_shim.c)
