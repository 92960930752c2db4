# The paper's scenario over a faulty bus: 5 % frame loss, and delay jitter of two periods.
ufm_command_test(NAME robustness_faulty_bus
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_robust.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/out
  LABELS faults integration NETNS TIMEOUT 300)
set_tests_properties(robustness_faulty_bus PROPERTIES ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
ufm_test_alone(robustness_faulty_bus)

# The same faults in virtual time (tools/vstack): drawn from the same seeds on the same frames at
# the same times on every run, so the loop's stability is asserted, not only printed.
ufm_command_test(NAME robustness_faulty_bus_virtual
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_robust.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/virtual --virtual
  LABELS faults TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
