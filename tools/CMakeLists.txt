# Build-side parts of the tools: benchmark programs (run by tools/bench, never by CTest).
add_subdirectory(benchmarks)

add_executable(can_record src/can_record.c)
ufm_target_defaults(can_record)
target_link_libraries(can_record PRIVATE ufm_protocol)

# In-process closed loop (no transport) for sweeps and tuning: the same core as the controller.
add_executable(closedloop src/closedloop.cpp)
ufm_target_defaults(closedloop)
target_link_libraries(closedloop PRIVATE ufm_ctl_core ufm_plant)
