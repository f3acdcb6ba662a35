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
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# Ipopt headers are not -Wextra clean; treat them as system headers.
set_target_properties(PkgConfig::IPOPT PROPERTIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${IPOPT_INCLUDE_DIRS}")
find_package(Threads REQUIRED)

# The JSON Schemas are compiled into the binary so that the tool validates
# against exactly the files in schemas/ (no install-path lookup at run time).
set(HELISYNTH_SCHEMA_HEADER ${CMAKE_BINARY_DIR}/generated/helisynth/schemas_embedded.hpp)
add_custom_command(
  OUTPUT ${HELISYNTH_SCHEMA_HEADER}
  COMMAND ${CMAKE_COMMAND}
          -DOUT=${HELISYNTH_SCHEMA_HEADER}
          -DPROBLEM=${CMAKE_SOURCE_DIR}/schemas/problem.schema.json
          -DCERTIFICATE=${CMAKE_SOURCE_DIR}/schemas/certificate.schema.json
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_schemas.cmake
  DEPENDS ${CMAKE_SOURCE_DIR}/schemas/problem.schema.json
          ${CMAKE_SOURCE_DIR}/schemas/certificate.schema.json
          ${CMAKE_SOURCE_DIR}/cmake/embed_schemas.cmake
  COMMENT "Embedding JSON schemas")

file(GLOB HELISYNTH_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
add_library(helisynth_core STATIC ${HELISYNTH_CORE_SOURCES} ${HELISYNTH_SCHEMA_HEADER})
target_include_directories(helisynth_core
  PUBLIC ${CMAKE_SOURCE_DIR}/include
  PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(helisynth_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::IPOPT NLopt::nlopt Threads::Threads)
target_compile_definitions(helisynth_core PUBLIC HELISYNTH_VERSION="${PROJECT_VERSION}")
target_compile_options(helisynth_core PRIVATE -Wall -Wextra)

file(GLOB HELISYNTH_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(helisynth ${HELISYNTH_CLI_SOURCES})
target_link_libraries(helisynth PRIVATE helisynth_core CLI11::CLI11 Threads::Threads)
target_compile_options(helisynth PRIVATE -Wall -Wextra)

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
