# HELISYNTH_STATIC (issue 18): the release `helisynth` binary links what is slow to load as static
# archives, so that the dynamic loader has almost nothing to do at start-up: Ipopt, MUMPS (seq)
# and its Scotch ordering, OpenBLAS with its own LAPACK (libopenblas-serial-dev's libopenblas.a,
# the same code the dynamic build runs through liblapack.so.3 -> openblas-serial; not the
# reference liblapack.a), the Fortran runtime, libcrypto, libstdc++ and libgcc. NLopt stays a
# shared library (Debian has no static one; libnlopt.so.0 needs only libc and libm).
#
# Only the executables that helisynth_link_like_release() names are linked this way (helisynth, and
# bench/ipopt_floor, which measures a process of the release binary's shape): helisynth_core is the
# same archive of objects either way, and the tests and the other benchmarks keep linking it
# against the shared libraries (faster links, and the development build stays dynamic). The switch is the target property
# HELISYNTH_STATIC_LINK of the executable being linked: the core's link interface picks the
# static archives or the shared libraries from it.
#
# Included after the helisynth and helisynth_cli targets are defined.

set(helisynth_static_default OFF)
if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT HELISYNTH_FUZZ AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(helisynth_static_default ON)
endif()
option(HELISYNTH_STATIC "Link the helisynth binary statically against Ipopt, MUMPS, OpenBLAS, libgfortran, libcrypto, libstdc++ (default: ON for Release)" ${helisynth_static_default})

# Links `target` as the release binary is: the static archives, libstdc++ and libgcc when
# HELISYNTH_STATIC is on; the shared libraries otherwise.
function(helisynth_link_like_release target)
  if(HELISYNTH_STATIC)
    set_property(TARGET ${target} PROPERTY HELISYNTH_STATIC_LINK ON)
    target_link_options(${target} PRIVATE -static-libstdc++ -static-libgcc)
  endif()
endfunction()

if(NOT HELISYNTH_STATIC)
  return()
endif()

# An archive by its file name, or a configure error naming the Debian package that ships it.
function(helisynth_find_archive var file package)
  find_library(${var} NAMES ${file} NAMES_PER_DIR
               PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/openblas-serial /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib
               NO_DEFAULT_PATH)
  if(NOT ${var})
    message(FATAL_ERROR "HELISYNTH_STATIC: ${file} not found: install ${package} (scripts/setup.sh does), or configure with -DHELISYNTH_STATIC=OFF")
  endif()
endfunction()
# libgfortran.a and libquadmath.a live in gcc's own folder.
function(helisynth_find_gcc_archive var file package)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${file}
                  OUTPUT_VARIABLE path OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(NOT IS_ABSOLUTE "${path}" OR NOT EXISTS "${path}")
    message(FATAL_ERROR "HELISYNTH_STATIC: ${file} not found by ${CMAKE_CXX_COMPILER}: install ${package} (scripts/setup.sh does), or configure with -DHELISYNTH_STATIC=OFF")
  endif()
  set(${var} "${path}" CACHE FILEPATH "${file}")
endfunction()

helisynth_find_archive(HELISYNTH_A_IPOPT libipopt.a coinor-libipopt-dev)
helisynth_find_archive(HELISYNTH_A_DMUMPS libdmumps_seq.a libmumps-seq-dev)
helisynth_find_archive(HELISYNTH_A_MUMPS_COMMON libmumps_common_seq.a libmumps-seq-dev)
helisynth_find_archive(HELISYNTH_A_PORD libpord_seq.a libmumps-seq-dev)
helisynth_find_archive(HELISYNTH_A_MPISEQ libmpiseq_seq.a libmumps-seq-dev)
helisynth_find_archive(HELISYNTH_A_ESMUMPS libesmumps.a libscotch-dev)
helisynth_find_archive(HELISYNTH_A_SCOTCH libscotch.a libscotch-dev)
helisynth_find_archive(HELISYNTH_A_SCOTCHERR libscotcherr.a libscotch-dev)
helisynth_find_archive(HELISYNTH_A_OPENBLAS libopenblas.a libopenblas-serial-dev)
helisynth_find_archive(HELISYNTH_A_CRYPTO libcrypto.a libssl-dev)
helisynth_find_gcc_archive(HELISYNTH_A_GFORTRAN libgfortran.a libgfortran-12-dev)
helisynth_find_gcc_archive(HELISYNTH_A_QUADMATH libquadmath.a libgcc-12-dev)
if(NOT HELISYNTH_A_OPENBLAS MATCHES "openblas-serial")
  message(FATAL_ERROR "HELISYNTH_STATIC: ${HELISYNTH_A_OPENBLAS} is not libopenblas-serial-dev's archive")
endif()

# In link order: Ipopt, MUMPS and its orderings, then the BLAS/LAPACK and Fortran runtime they use.
set(HELISYNTH_STATIC_ARCHIVES
  ${HELISYNTH_A_IPOPT} ${HELISYNTH_A_DMUMPS} ${HELISYNTH_A_MUMPS_COMMON} ${HELISYNTH_A_PORD}
  ${HELISYNTH_A_MPISEQ} ${HELISYNTH_A_ESMUMPS} ${HELISYNTH_A_SCOTCH} ${HELISYNTH_A_SCOTCHERR}
  ${HELISYNTH_A_OPENBLAS} ${HELISYNTH_A_GFORTRAN} ${HELISYNTH_A_QUADMATH} ${HELISYNTH_A_CRYPTO}
  m dl Threads::Threads)

# The core's link interface: the shared Ipopt, LAPACK/BLAS and libcrypto unless the executable
# being linked asks for the static archives.
set(is_static "$<BOOL:$<TARGET_PROPERTY:HELISYNTH_STATIC_LINK>>")
set(shared_deps PkgConfig::IPOPT OpenSSL::Crypto ${LAPACK_LIBRARIES})
get_target_property(core_interface helisynth_core INTERFACE_LINK_LIBRARIES)
set(new_interface)
foreach(item IN LISTS core_interface)
  set(plain "${item}")
  if(plain MATCHES "^\\$<LINK_ONLY:(.*)>$")
    set(plain "${CMAKE_MATCH_1}")
  endif()
  if(plain IN_LIST shared_deps)
    list(APPEND new_interface "$<$<NOT:${is_static}>:${item}>")
  else()
    list(APPEND new_interface "${item}")
  endif()
endforeach()
list(APPEND new_interface "$<LINK_ONLY:$<${is_static}:${HELISYNTH_STATIC_ARCHIVES}>>")
set_property(TARGET helisynth_core PROPERTY INTERFACE_LINK_LIBRARIES "${new_interface}")

helisynth_link_like_release(helisynth)
message(STATUS "HELISYNTH_STATIC: helisynth links Ipopt, MUMPS, OpenBLAS (${HELISYNTH_A_OPENBLAS}), libgfortran, libcrypto, libstdc++ statically; NLopt shared")

# The same command line linked against the shared libraries, for the test that compares the two
# binaries' certificates (tests/static_same_answers.py); not installed.
if(BUILD_TESTING)
  add_executable(helisynth_dynamic $<TARGET_OBJECTS:helisynth_cli>)
  target_link_libraries(helisynth_dynamic PRIVATE helisynth::core CLI11::CLI11 Threads::Threads)
endif()
