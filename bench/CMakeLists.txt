file(GLOB HELISYNTH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${HELISYNTH_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE helisynth::core benchmark::benchmark)
  helisynth_warnings(${name})
  target_compile_definitions(${name} PRIVATE HELISYNTH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The barrier's derivatives are benchmarked on their own (internal header in src/).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
endforeach()

# The floor of an Ipopt-driven process (issue 18; bench/startup.py runs it): linked as the
# release binary is (static Ipopt, OpenBLAS, libstdc++ when HELISYNTH_STATIC), not a Google
# Benchmark program because what it measures is a whole process.
add_executable(ipopt_floor ${CMAKE_CURRENT_SOURCE_DIR}/ipopt_floor.cpp)
target_link_libraries(ipopt_floor PRIVATE helisynth::core)
target_include_directories(ipopt_floor PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_include_directories(ipopt_floor SYSTEM PRIVATE $<TARGET_PROPERTY:PkgConfig::IPOPT,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_options(ipopt_floor PRIVATE $<TARGET_PROPERTY:PkgConfig::IPOPT,INTERFACE_COMPILE_OPTIONS>)
helisynth_warnings(ipopt_floor)
helisynth_link_like_release(ipopt_floor)
