find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB HELISYNTH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${HELISYNTH_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE helisynth::core GTest::gtest GTest::gtest_main)
  helisynth_warnings(${name})
  # White-box tests (the barrier derivatives) include internal headers from src/.
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE
    HELISYNTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HELISYNTH_BINARY="$<TARGET_FILE:helisynth>")
  add_dependencies(${name} helisynth)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endforeach()

# A real Slurm job-array sweep on a throwaway local cluster (root, slurm-wlm, munge):
# run alone with `ctest --test-dir build -L slurm`.
add_test(NAME slurm_array_sweep
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_array_sweep.sh $<TARGET_FILE:helisynth>)
set_tests_properties(slurm_array_sweep PROPERTIES LABELS slurm TIMEOUT 600 RUN_SERIAL TRUE)
# The Slurm scripts' argument and process hygiene (issue 19 item 6): injection attempts, N,
# OUTDIR with % and backslashes, stop with foreign pid files, a failed start (root, munge).
add_test(NAME slurm_scripts
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_scripts.sh $<TARGET_FILE:helisynth>)
set_tests_properties(slurm_scripts PROPERTIES LABELS slurm TIMEOUT 300 RUN_SERIAL TRUE)

# The README's GNU parallel one-liners (local jobs, and the -S host-list form on ":", this host).
add_test(NAME parallel_sweep
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/parallel_sweep.sh $<TARGET_FILE:helisynth>)
set_tests_properties(parallel_sweep PROPERTIES TIMEOUT 600)

# The plotting scripts on the tool's own output (issue 17 item 5), with Debian's python3 (numpy,
# matplotlib; scripts/setup.sh installs them).
add_test(NAME plots
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_plots.py $<TARGET_FILE:helisynth>)
set_tests_properties(plots PROPERTIES TIMEOUT 600)

# Every shell block of README.md and docs/GUIDE.md run against the binary, its transcript checked
# (issue 17 "What must be shown"); blocks that cannot run here are listed in the test (bash -n).
add_test(NAME docs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_docs.py $<TARGET_FILE:helisynth>)
set_tests_properties(docs PROPERTIES TIMEOUT 600)

# The layers of src/ as docs/ARCHITECTURE.md names them, and the Newton-engine option (issue 20).
add_test(NAME layout COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_layout.py)
set_tests_properties(layout PROPERTIES TIMEOUT 600)
