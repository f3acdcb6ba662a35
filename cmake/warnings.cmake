# Warning flags for every target of the project (library, executable, tests, benchmarks).
# HELISYNTH_WERROR (CI passes -DHELISYNTH_WERROR=ON) turns them into errors.
function(helisynth_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  if(HELISYNTH_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
