# The vcan tests: a real SocketCAN vcan0 inside a virtual machine (tools/vm-run, SPEC section 7),
# since the development and CI kernels have no CAN. One boot for all three (the fixture vcan_vm:
# vcan_guests.sh runs each test's guest half in turn), about 4-6 minutes under TCG; each test
# then checks its part on the host. They fail, never skip, when the VM cannot run.
add_executable(can_raw_probe can_raw_probe.c)
ufm_target_defaults(can_raw_probe)
add_executable(can_ifdown_probe can_ifdown_probe.c)
ufm_target_defaults(can_ifdown_probe)

ufm_command_test(NAME vcan_vm
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_vm.sh ${PROJECT_SOURCE_DIR}/tools/vm-run ${CMAKE_BINARY_DIR} ${UFM_PYTHON}
          $<TARGET_FILE:can_raw_probe> $<TARGET_FILE:can_ifdown_probe> ${CMAKE_CURRENT_BINARY_DIR}/vm
  LABELS vcan
  TIMEOUT 1500)
# The VM has one vCPU and the host two: it takes none of the suite's CPUs (ufm_test_own_cpu), and
# the rest of the suite, the real-time tests too, runs beside it.
# COST: first, even on a fresh tree with no timings yet, so that the rest runs beside it.
set_tests_properties(vcan_vm PROPERTIES FIXTURES_SETUP vcan_vm COST 10000)
ufm_test_own_cpu(vcan_vm)

# A PF_CAN raw socket with kernel timestamps and candump -L against cansend, the log decoded with
# cantools against ufm_vcan_test.dbc.
ufm_command_test(NAME vcan_smoke
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_smoke.sh ${UFM_PYTHON} ${CMAKE_CURRENT_BINARY_DIR}/vm/vcan_smoke
  LABELS vcan
  TIMEOUT 120)

# The two processes over vcan0, the bus recorded by candump and decoded with protocol/ufm.dbc on
# the host, against the same run on the host's loopback bus.
ufm_command_test(NAME vcan_stack
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_stack.sh ${CMAKE_BINARY_DIR} ${UFM_PYTHON} ${UFM_DBC}
          ${CMAKE_CURRENT_BINARY_DIR}/vm/vcan_stack
  LABELS vcan integration
  TIMEOUT 300)

# vcan0 set down and up under the running stack (issue #8's interface fault): what a raw socket
# sees then (can_ifdown_probe), a lockstep run that must ride through a 0.5 s outage unchanged, a
# real-time run whose watchdogs must trip on a 1 s outage and recover.
ufm_command_test(NAME vcan_ifdown
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vcan_ifdown.sh ${CMAKE_BINARY_DIR} ${UFM_PYTHON} ${UFM_DBC}
          ${CMAKE_CURRENT_BINARY_DIR}/vm/vcan_ifdown
  LABELS vcan faults
  TIMEOUT 300)
set_tests_properties(vcan_smoke vcan_stack vcan_ifdown PROPERTIES FIXTURES_REQUIRED vcan_vm)
