cmake_minimum_required(VERSION 3.16)
project(helisynth VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_TESTING "Build the GoogleTest suite" ON)
option(HELISYNTH_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HELISYNTH_WERROR "Treat compiler warnings as errors (CI)" OFF)

# ccache, when installed, makes rebuilds (and builds in a second worktree) cheap; it never
# changes what is compiled.
find_program(HELISYNTH_CCACHE ccache)
if(HELISYNTH_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${HELISYNTH_CCACHE})
endif()

include(GNUInstallDirs)
include(${PROJECT_SOURCE_DIR}/cmake/warnings.cmake)

option(HELISYNTH_FUZZ "Build the libFuzzer targets in fuzz/ (clang; instruments the whole tree)" OFF)
if(HELISYNTH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HELISYNTH_FUZZ needs clang (e.g. CXX=clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(NLopt REQUIRED)
# libcrypto: the certificate digest (SHA-256) comes from OpenSSL, not a hand-written copy.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# Boost.Odeint (header-only) integrates the closed loop.
find_package(Boost 1.71 REQUIRED)
# LAPACK (OpenBLAS's): the dense factorisation of the centring Hessian inside Ipopt.
find_package(LAPACK REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# Ipopt headers are not -Wextra clean; treat them as system headers.
set_target_properties(PkgConfig::IPOPT PROPERTIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${IPOPT_INCLUDE_DIRS}")
find_package(Threads REQUIRED)

# The JSON Schemas are compiled into the binary so that the tool validates
# against exactly the files in schemas/ (no install-path lookup at run time).
set(HELISYNTH_SCHEMA_HEADER ${PROJECT_BINARY_DIR}/generated/helisynth/schemas_embedded.hpp)
add_custom_command(
  OUTPUT ${HELISYNTH_SCHEMA_HEADER}
  COMMAND ${CMAKE_COMMAND}
          -DOUT=${HELISYNTH_SCHEMA_HEADER}
          -DPROBLEM=${PROJECT_SOURCE_DIR}/schemas/problem.schema.json
          -DCERTIFICATE=${PROJECT_SOURCE_DIR}/schemas/certificate.schema.json
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_schemas.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/schemas/problem.schema.json
          ${PROJECT_SOURCE_DIR}/schemas/certificate.schema.json
          ${PROJECT_SOURCE_DIR}/cmake/embed_schemas.cmake
  COMMENT "Embedding JSON schemas")
# A target of its own rather than a source of helisynth_core, so that the core has no generated
# source and the command line's objects need not wait for the core's (OPTIMIZE_DEPENDENCIES below).
add_custom_target(helisynth_schemas DEPENDS ${HELISYNTH_SCHEMA_HEADER})

# The folders of src/ are the layers (docs/ARCHITECTURE.md): one glob per folder, and the
# Newton engine under the barrier method is a folder of its own, chosen here (as SCS chooses
# its linear-system backend). Private headers are included by their path below src/.
set(HELISYNTH_NEWTON_ENGINE "ipopt" CACHE STRING "Newton engine of the barrier method (a folder in src/solver/)")
set_property(CACHE HELISYNTH_NEWTON_ENGINE PROPERTY STRINGS ipopt)
if(NOT IS_DIRECTORY ${PROJECT_SOURCE_DIR}/src/solver/${HELISYNTH_NEWTON_ENGINE})
  message(FATAL_ERROR "HELISYNTH_NEWTON_ENGINE=${HELISYNTH_NEWTON_ENGINE}: no folder src/solver/${HELISYNTH_NEWTON_ENGINE} (available: ipopt)")
endif()
set(HELISYNTH_CORE_SOURCES)
foreach(layer formats solver solver/${HELISYNTH_NEWTON_ENGINE} proof loop studies)
  file(GLOB layer_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${layer}/*.cpp)
  list(APPEND HELISYNTH_CORE_SOURCES ${layer_sources})
endforeach()
add_library(helisynth_core STATIC ${HELISYNTH_CORE_SOURCES})
add_dependencies(helisynth_core helisynth_schemas)
# No FMA contraction anywhere in the core: a replay's portable arithmetic (src/loop/portable_math.hpp)
# and a campaign's draws are defined as separately rounded IEEE operations. x86-64's baseline has no
# FMA, so this changes no instruction there; it keeps a build with -march=native or -mfma giving
# the same bits.
target_compile_options(helisynth_core PRIVATE -ffp-contract=off)
# MODEL.md section 8: a campaign's draws lo + (hi - lo) * U are separately rounded operations.
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/studies/campaign_draws.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# The replay's hot path is written in plain doubles so that no load straddles two stores
# (src/loop/f1_products.hpp); GCC's vectorizers would pair them up again. Exact arithmetic
# either way: the flag changes speed, not results. Without the precompiled header, whose
# optimisation settings GCC would apply to these files' functions instead.
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/loop/controller.cpp ${PROJECT_SOURCE_DIR}/src/loop/plant.cpp
  PROPERTIES COMPILE_OPTIONS -fno-tree-vectorize SKIP_PRECOMPILE_HEADERS ON)
target_include_directories(helisynth_core
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(helisynth_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Boost::headers
  PRIVATE PkgConfig::IPOPT NLopt::nlopt OpenSSL::Crypto Threads::Threads ${LAPACK_LIBRARIES})
target_compile_definitions(helisynth_core PUBLIC HELISYNTH_VERSION="${PROJECT_VERSION}")
helisynth_warnings(helisynth_core)
# What the executable, the tests and the benchmarks link to.
add_library(helisynth::core ALIAS helisynth_core)

file(GLOB HELISYNTH_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/cli/*.cpp)
# The command line as objects: the release binary links them statically (cmake/static.cmake),
# the test of same answers also links them against the shared libraries.
add_library(helisynth_cli OBJECT ${HELISYNTH_CLI_SOURCES})
target_link_libraries(helisynth_cli PUBLIC helisynth::core CLI11::CLI11 Threads::Threads)
target_include_directories(helisynth_cli PRIVATE ${PROJECT_SOURCE_DIR}/src)
helisynth_warnings(helisynth_cli)
# The objects of the command line need the core's headers, not its archive: they compile while
# the core does (on 2 cores, the last core TUs and the command line's batches overlap).
set_target_properties(helisynth_cli PROPERTIES OPTIMIZE_DEPENDENCIES ON)
add_executable(helisynth $<TARGET_OBJECTS:helisynth_cli>)
target_link_libraries(helisynth PRIVATE helisynth::core CLI11::CLI11 Threads::Threads)

include(${PROJECT_SOURCE_DIR}/cmake/static.cmake)
include(${PROJECT_SOURCE_DIR}/cmake/pch.cmake)
include(${PROJECT_SOURCE_DIR}/cmake/unity.cmake)

install(TARGETS helisynth RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/helisynth/schemas)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/problems/ DESTINATION ${CMAKE_INSTALL_DATADIR}/helisynth/problems)
include(${PROJECT_SOURCE_DIR}/cmake/package.cmake)

if(BUILD_TESTING)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HELISYNTH_FUZZ)
  add_subdirectory(fuzz)
endif()
if(HELISYNTH_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
