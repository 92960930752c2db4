# Compiler flags every target of ours gets through ufm_target_defaults(). Never fast-math (the -f flag): it lets
# the compiler delete the isnan/isinf guards the safe state depends on (SPEC section 5).
# ufm_warnings is the part without instrumentation, for code that is loaded into programs that
# are not ours (the lcm-logger preload: an ASan-built library cannot go into an uninstrumented
# process).
add_library(ufm_warnings INTERFACE)
target_compile_options(ufm_warnings INTERFACE
  -Wall -Wextra -Wshadow -Wformat=2 -Wundef
  $<$<COMPILE_LANGUAGE:C>:-Wstrict-prototypes -Wmissing-prototypes>
  -fno-fast-math)
if(UFM_WERROR)
  target_compile_options(ufm_warnings INTERFACE -Werror)
endif()
add_library(ufm_defaults INTERFACE)
target_link_libraries(ufm_defaults INTERFACE ufm_warnings)
if(UFM_FUZZ)
  # libFuzzer (tests/fuzz, tools/fuzz): coverage instrumentation everywhere, ASan + UBSan with
  # it; the fuzz targets themselves add -fsanitize=fuzzer for libFuzzer's main.
  if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "UFM_FUZZ=ON needs clang: configure with CC=clang CXX=clang++ (tools/fuzz does)")
  endif()
  target_compile_options(ufm_defaults INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(ufm_defaults INTERFACE -fsanitize=address,undefined)
elseif(UFM_SANITIZE)
  target_compile_options(ufm_defaults INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(ufm_defaults INTERFACE -fsanitize=address,undefined)
endif()
if(UFM_COVERAGE)
  # gcov's arc counters (tools/coverage reads them with gcovr), unoptimised so that a branch of
  # the source is a branch of the object code
  target_compile_options(ufm_defaults INTERFACE --coverage -O0)
  target_link_options(ufm_defaults INTERFACE --coverage)
endif()

function(ufm_target_defaults target)
  target_link_libraries(${target} PRIVATE ufm_defaults)
endfunction()
