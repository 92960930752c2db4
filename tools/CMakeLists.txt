# Build-side parts of the tools: benchmark programs (run by tools/bench, never by CTest).
add_subdirectory(benchmarks)

add_executable(can_record src/can_record.c)
ufm_target_defaults(can_record)
target_link_libraries(can_record PRIVATE ufm_protocol)

# Per-CPU wake-up latency with times, for attributing deadline misses (tools/soak).
add_executable(latency_probe src/latency_probe.c)
ufm_target_defaults(latency_probe)
target_link_libraries(latency_probe PRIVATE ufm_common) # pthreads come with it

# In-process closed loop (no transport) for sweeps and tuning: the same core as the controller.
add_executable(closedloop src/closedloop.cpp)
ufm_target_defaults(closedloop)
target_link_libraries(closedloop PRIVATE ufm_ctl_config ufm_plant)

# The controller's model terms at a pose and the boundary layer's modes (docs/fast-subsystem.md).
add_executable(slow_terms src/slow_terms.c)
ufm_target_defaults(slow_terms)
target_link_libraries(slow_terms PRIVATE ufm_model ufm_common)
# The shared sections' keys and ranges for docs/configuration.md (test tools_config_ref).
add_executable(config_ref src/config_ref.c)
ufm_target_defaults(config_ref)
target_link_libraries(config_ref PRIVATE ufm_common)
add_executable(mode_shapes src/mode_shapes.c)
ufm_target_defaults(mode_shapes)
target_link_libraries(mode_shapes PRIVATE ufm_model ufm_common)

# Both nodes on virtual clocks and an in-memory bus: the deadline and fault policy, exactly.
add_executable(vstack src/vstack.c)
ufm_target_defaults(vstack)
target_link_libraries(vstack PRIVATE ufm_ctl_node ufm_plant_node)
set_target_properties(vstack PROPERTIES LINKER_LANGUAGE CXX)

# Loop timing beside cyclictest, idle and under load, at 1 and 2 kHz (about 3 minutes).
ufm_add_bench_command(${PROJECT_SOURCE_DIR}/tools/timing --bench --seconds 20 --build-dir ${CMAKE_BINARY_DIR}
                      --out ${CMAKE_BINARY_DIR}/timing)
# The CAN protocol's bus-load budget from the DBC.
ufm_add_bench_command(${UFM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/busload.py --dbc ${UFM_DBC})

# Preloaded into lcm-logger so that its subscription queue outlasts scheduling hiccups (the
# source says why); tools/run_stack.py uses it.
add_library(ufm_lcm_queue SHARED src/lcm_queue_preload.c)
target_link_libraries(ufm_lcm_queue PRIVATE ufm_warnings) # never instrumented: see UfmWarnings
target_link_libraries(ufm_lcm_queue PRIVATE PkgConfig::LCM ${CMAKE_DL_LIBS})

# A recorded bus log through the controller node, cycle by cycle (tools/replay, docs/replay.md).
add_executable(ctl_replay src/replay.c)
ufm_target_defaults(ctl_replay)
target_link_libraries(ctl_replay PRIVATE ufm_ctl_node)

# The bus of a wire: transport: classic CAN at a bit rate between the nodes, in real time.
add_executable(can_wire_bus src/can_wire_bus.c)
ufm_target_defaults(can_wire_bus)
target_link_libraries(can_wire_bus PRIVATE ufm_protocol ufm_common)
