# libFuzzer targets (only with -DUFM_FUZZ=ON and clang; see tools/fuzz). Every target of the
# project is then instrumented for coverage and built with ASan + UBSan (UfmWarnings.cmake); the
# fuzzers add libFuzzer's main. CTest runs each fuzzer once over its seed corpus (no mutation):
# a regression check that every kept input still passes; tools/fuzz does the actual fuzzing.
function(ufm_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  ufm_target_defaults(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  ufm_command_test(NAME ${name}_corpus
    COMMAND $<TARGET_FILE:${name}> -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
    LABELS faults TIMEOUT 120)
endfunction()

ufm_fuzzer(fuzz_can_frame SOURCES fuzz_can_frame.c LIBS ufm_protocol)
target_include_directories(fuzz_can_frame PRIVATE ${PROJECT_BINARY_DIR}/protocol/gen) # ufm_can_limits.h
ufm_fuzzer(fuzz_config SOURCES fuzz_config.c LIBS ufm_common)
