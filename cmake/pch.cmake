# Precompiled headers (issue 18 item 3), where they measurably pay (docs/PERFORMANCE.md, issue 18):
# every command-line TU includes CLI11 (header-only in Debian: ~6.7 s of CPU to parse alone,
# against ~1.9 s for nlohmann/json.hpp and ~1.5 s for Eigen/Dense), and most core TUs include
# nlohmann-json and Eigen through the public headers. One PCH per target, built once.
# Included after the helisynth_core and helisynth_cli targets are defined.
option(HELISYNTH_PCH "Precompiled headers for the core (nlohmann-json, Eigen) and the command line (+ CLI11)" ON)
if(NOT HELISYNTH_PCH)
  return()
endif()
target_precompile_headers(helisynth_core PRIVATE <nlohmann/json.hpp> <Eigen/Dense>)
target_precompile_headers(helisynth_cli PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <Eigen/Dense>)
# ccache caches a TU compiled with a precompiled header only with these sloppiness settings
# (ccache manual, "Precompiled headers"); without them every such TU would be a cache miss.
if(HELISYNTH_CCACHE)
  get_target_property(launcher helisynth_core CXX_COMPILER_LAUNCHER)
  if(launcher STREQUAL "${HELISYNTH_CCACHE}")
    set(launcher ${CMAKE_COMMAND} -E env CCACHE_SLOPPINESS=pch_defines,time_macros ${HELISYNTH_CCACHE})
    set_property(TARGET helisynth_core helisynth_cli PROPERTY CXX_COMPILER_LAUNCHER ${launcher})
  endif()
endif()
