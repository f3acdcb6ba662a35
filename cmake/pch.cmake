# Precompiled headers (issue 18 item 3), only where they measurably pay (docs/PERFORMANCE.md,
# issue 18): most core TUs include nlohmann-json and Eigen through the public headers (~1.9 s and
# ~1.5 s of CPU to parse alone); one PCH for the core saves more than the ~9 s it costs to build.
# Not for the command line: with CLI11 + nlohmann + Eigen precompiled its TUs took as long as
# without (14.8 s against 14.2 s: code generation, not parsing, dominates them) plus 13 s for the
# PCH itself.
# Included after the helisynth_core and helisynth_cli targets are defined.
option(HELISYNTH_PCH "Precompiled headers for the core library (nlohmann-json, Eigen)" ON)
if(NOT HELISYNTH_PCH)
  return()
endif()
target_precompile_headers(helisynth_core PRIVATE <nlohmann/json.hpp> <Eigen/Dense>)
# ccache caches a TU compiled with a precompiled header only with these sloppiness settings
# (ccache manual, "Precompiled headers"); without them every such TU would be a cache miss.
if(HELISYNTH_CCACHE)
  get_target_property(launcher helisynth_core CXX_COMPILER_LAUNCHER)
  if(launcher STREQUAL "${HELISYNTH_CCACHE}")
    set(launcher ${CMAKE_COMMAND} -E env CCACHE_SLOPPINESS=pch_defines,time_macros ${HELISYNTH_CCACHE})
    set_property(TARGET helisynth_core PROPERTY CXX_COMPILER_LAUNCHER ${launcher})
  endif()
endif()
