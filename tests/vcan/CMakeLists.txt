# vcan smoke test: a real SocketCAN vcan0 inside a virtual machine (tools/vm-run, SPEC section 7),
# since the development and CI kernels have no CAN. One boot: 20-35 s, about 60 s on a loaded
# host. It fails, never skips, when the VM cannot run.
add_executable(can_raw_probe can_raw_probe.c)
ufm_target_defaults(can_raw_probe)

ufm_command_test(NAME vcan_smoke
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_smoke.sh
          ${PROJECT_SOURCE_DIR}/tools/vm-run $<TARGET_FILE:can_raw_probe> ${UFM_PYTHON}
          ${CMAKE_CURRENT_BINARY_DIR}/vcan_smoke
  LABELS vcan
  TIMEOUT 600)

# The two processes over a real vcan0 in the VM, the bus recorded by candump and decoded with
# protocol/ufm.dbc on the host (one more boot).
ufm_command_test(NAME vcan_stack
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_stack.sh ${PROJECT_SOURCE_DIR}/tools/vm-run ${CMAKE_BINARY_DIR}
          ${UFM_PYTHON} ${UFM_DBC} ${CMAKE_CURRENT_BINARY_DIR}/vcan_stack
  LABELS vcan integration
  TIMEOUT 960)

# vcan0 set down and up under the running stack (issue #8's interface fault), one more boot:
# what a raw socket sees then (can_ifdown_probe), a lockstep run that must ride through a 0.5 s
# outage unchanged, a real-time run whose watchdogs must trip on a 1 s outage and recover.
# About 2-3 minutes.
add_executable(can_ifdown_probe can_ifdown_probe.c)
ufm_target_defaults(can_ifdown_probe)
ufm_command_test(NAME vcan_ifdown
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_ifdown.sh ${PROJECT_SOURCE_DIR}/tools/vm-run ${CMAKE_BINARY_DIR}
          ${UFM_PYTHON} ${UFM_DBC} $<TARGET_FILE:can_ifdown_probe> ${CMAKE_CURRENT_BINARY_DIR}/vcan_ifdown
  LABELS vcan faults
  TIMEOUT 960)

# A TCG virtual machine is slow and reads the live root file system: run the VM tests one at a
# time and alone, so that neither competes with the other or with the rest of the suite.
set_tests_properties(vcan_smoke vcan_stack vcan_ifdown PROPERTIES RUN_SERIAL TRUE)
