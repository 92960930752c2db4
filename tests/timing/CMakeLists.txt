# The deadline and fault policy in virtual time (tools/vstack): exact events at exact cycles for
# stalls, late wake-ups, stalls of the machine, a bus outage and a killed and restarted peer.
# Label faults only: nothing in it depends on the host's timing, so the sanitizer run has it too.
ufm_command_test(NAME timing_policy_virtual
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_policy.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/policy
  LABELS faults TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")

# The same stall hooks in real time: only what a stall of the machine cannot break is asserted.
ufm_command_test(NAME timing_stall_injection
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_stall.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/stall
  LABELS timing faults NETNS TIMEOUT 300)
set_tests_properties(timing_stall_injection PROPERTIES ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
ufm_test_alone(timing_stall_injection)

# The per-CPU latency probe the soak attributes misses with: flags, output, attribution.
ufm_command_test(NAME timing_latency_probe
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_latency_probe.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/probe
  LABELS timing TIMEOUT 60)
