# Unity builds (issue 18 item 3): the build of `helisynth` was ~410 s of compile CPU, and most of
# it was GCC generating the same inline functions (CLI11's App/Option/Formatter, nlohmann-json's
# parser and serializers, Eigen's kernels) again in every translation unit: code generation, which
# a precompiled header does not save (cmake/pch.cmake). Compiling several files of one layer as
# one TU generates them once per batch. Measured with CCACHE_DISABLE=1, both trees built at the
# same time on the same 2-core machine (docs/PERFORMANCE.md, "The build"): the command line's 14
# TUs 144 s -> 43 s in 2 batches, the core's 262 s -> 164 s in 5 groups.
#
# A unity build puts the files of a batch in one anonymous namespace: two helpers with the same
# name and signature fail the build ("redefinition"), which is how a clash shows up. The groups
# below are chosen so that none clashes; a file named in no group (a new one, too) is compiled on
# its own, as before. No behaviour change: the same functions are compiled, with the same flags.
#
# Included after the helisynth_core and helisynth_cli targets are defined.

# The command line: 2 batches, one per core of a 2-core machine. helisynth and helisynth_dynamic
# (cmake/static.cmake) link the same objects.
option(HELISYNTH_UNITY_CLI "Compile src/cli/*.cpp as a unity build (2 batches)" ON)
if(HELISYNTH_UNITY_CLI)
  get_target_property(cli_sources helisynth_cli SOURCES)
  list(LENGTH cli_sources cli_count)
  math(EXPR cli_batch "(${cli_count} + 1) / 2")
  set_target_properties(helisynth_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${cli_batch})
endif()

# The core: explicit groups of files per layer. Left out, compiled one by one:
# - src/loop/*.cpp: controller.cpp and plant.cpp keep their own flags (-fno-tree-vectorize, no
#   precompiled header; CMakeLists.txt), and monitor.cpp, integrator.cpp and simulate.cpp each
#   define a helper `fmt`; the replay's files are not renamed for the build's sake. All five
#   together are ~12 s.
# - solver/lipschitz.cpp: its `mul_up`/`add_up` (one step up after round-to-nearest) are not
#   detail::mul_up/add_up of proof/directed_rounding.hpp, which solver/lmi.cpp uses (~2 s).
# - studies/campaign_draws.cpp: compiled with -ffp-contract=off (CMakeLists.txt; <1 s).
# - solver/ipopt/*.cpp: the engine folder, ~2 s.
# studies is split in two so that campaign_worst.cpp and nlopt_tune.cpp (each a `Search`), and
# campaign_verify.cpp and sweep_file.cpp (each a `shown`), are in different groups.
option(HELISYNTH_UNITY_CORE "Compile the core library's layers as unity groups (cmake/unity.cmake)" ON)
# Groups (UNITY_BUILD_MODE GROUP) need CMake 3.18; an older CMake would batch the whole core.
if(NOT HELISYNTH_UNITY_CORE OR CMAKE_VERSION VERSION_LESS 3.18)
  return()
endif()
set(helisynth_unity_formats
  certificate gain_export json_io json_schema json_text problem problem_plant problem_read
  problem_scenario schema_messages sdpa_export sdpa_import sha256 summary_json temp_file_guard)
set(helisynth_unity_solver
  barrier dense_kernels dense_solve lmi lmi_point path primal_dual recession reduce settings solve
  solve_dual)
set(helisynth_unity_proof rigorous verify verify_dual verify_form verify_lmi verify_replay)
set(helisynth_unity_studies
  campaign_plan campaign_source campaign_stats campaign_summary campaign_verify campaign_worst
  envelope feasibility_probe frontier)
set(helisynth_unity_studies_b
  nlopt_tune problem_edit sweep_csv sweep_file sweep_grid sweep_plan sweep_record sweep_run
  synthesise tune worker_pool)
set_target_properties(helisynth_core PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
foreach(group formats solver proof studies studies_b)
  string(REGEX REPLACE "_b$" "" layer ${group})
  foreach(name IN LISTS helisynth_unity_${group})
    set(file ${PROJECT_SOURCE_DIR}/src/${layer}/${name}.cpp)
    # A file renamed or removed must leave its group, not silently shrink it.
    if(NOT EXISTS ${file})
      message(FATAL_ERROR "cmake/unity.cmake: group ${group} names src/${layer}/${name}.cpp, which does not exist")
    endif()
    set_source_files_properties(${file} PROPERTIES UNITY_GROUP ${group})
  endforeach()
endforeach()
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/loop/controller.cpp ${PROJECT_SOURCE_DIR}/src/loop/plant.cpp
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
