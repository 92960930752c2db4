# Deadline policy by injection: both processes in real time with a stall hook in the controller.
ufm_command_test(NAME timing_stall_injection
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_stall.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/stall
  LABELS timing faults NETNS TIMEOUT 300)
set_tests_properties(timing_stall_injection PROPERTIES RUN_SERIAL TRUE
  ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")

# The per-CPU latency probe the soak attributes misses with: flags, output, attribution.
ufm_command_test(NAME timing_latency_probe
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_latency_probe.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/probe
  LABELS timing TIMEOUT 60)
