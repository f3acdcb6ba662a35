# libFuzzer targets (-DHELISYNTH_FUZZ=ON, clang only; see scripts/fuzz.sh). The whole tree is
# then built with -fsanitize=fuzzer-no-link,address,undefined (top-level CMakeLists.txt).
foreach(target fuzz_problem fuzz_certificate fuzz_verify fuzz_sweep_merge fuzz_sweep_resume)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE helisynth_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${target} PRIVATE HELISYNTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
