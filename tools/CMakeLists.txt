# Build-side parts of the tools: benchmark programs (run by tools/bench, never by CTest).
add_subdirectory(benchmarks)

add_executable(can_record src/can_record.c)
ufm_target_defaults(can_record)
target_link_libraries(can_record PRIVATE ufm_protocol)
