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

# The campaign reference data (tests/data/reference_campaign.json) is what
# scripts/reference_campaign.py computes (scipy, and pure-Python integers and floats).
add_test(NAME campaign_reference
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/reference_campaign.py --check)
set_tests_properties(campaign_reference PROPERTIES TIMEOUT 120)

# A replay's verdict does not depend on the processor's libm variant (FMA or plain, chosen by
# glibc at load time): synth under one and verify under the other; legacy certificates replayed
# in libm's arithmetic. Skipped (77) on a processor without FMA, where there is one variant.
add_test(NAME portable_arithmetic
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/portable_arithmetic.py $<TARGET_FILE:helisynth>)
set_tests_properties(portable_arithmetic PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)

# The layers of src/ as docs/ARCHITECTURE.md names them, and the Newton-engine option (issue 20).
add_test(NAME layout COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_layout.py)
set_tests_properties(layout PROPERTIES TIMEOUT 600)

# The static release binary and the same command line linked against the shared libraries give
# the same certificates for problems/*.json, every field but solver.seconds (issue 18 item 1).
if(TARGET helisynth_dynamic)
  add_test(NAME static_same_answers
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/static_same_answers.py
                   $<TARGET_FILE:helisynth> $<TARGET_FILE:helisynth_dynamic>)
  set_tests_properties(static_same_answers PROPERTIES TIMEOUT 600)
endif()

# The Debian package (cpack -G DEB into a temporary folder): control fields and Depends, files,
# the extracted binary's certificates and verify, and docs/GUIDE.md's CI recipes run against it
# (issue 18). Only for the static release binary, which is what the package ships; label package.
if(HELISYNTH_STATIC)
  add_test(NAME package
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_package.py
                   --cpack ${CMAKE_CPACK_COMMAND} --build ${PROJECT_BINARY_DIR}
                   --binary $<TARGET_FILE:helisynth> --version ${PROJECT_VERSION}
                   --static ON --manpage $<IF:$<BOOL:${HELISYNTH_HELP2MAN}>,ON,OFF>)
  set_tests_properties(package PROPERTIES LABELS package TIMEOUT 600 SKIP_RETURN_CODE 77)
endif()
