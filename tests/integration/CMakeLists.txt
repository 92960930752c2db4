# Both processes over the loopback CAN bus, telemetry recorded by lcm-logger, in a private
# network namespace. Alone (ufm_test_alone): lcm-logger must not starve behind other tests on 2 cores.
ufm_command_test(NAME integration_lockstep_loopback
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_lockstep.py ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/lockstep
  LABELS integration NETNS TIMEOUT 600)
set_tests_properties(integration_lockstep_loopback PROPERTIES ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
ufm_test_alone(integration_lockstep_loopback)

# `tools/run --spy`: lcm-spy under xvfb-run in the run's namespace, on its URL (one short run).
ufm_command_test(NAME integration_spy
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_spy.py ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/spy
  LABELS integration NETNS TIMEOUT 600)
set_tests_properties(integration_spy PROPERTIES ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
ufm_test_alone(integration_spy)

# The wire: bus (tools/can_wire_bus): a lockstep run's frames each take their own bits, start when
# asked for or when the bus comes free and win arbitration as identifiers say (against a second
# count of the bits), and replay bit for bit; a flood of identifier 0 holds TorqueCmd off the
# bus; 32 errors put a node bus-off. Relations of the bus's trace; alone, so that the recorder
# keeps up with the lockstep run.
ufm_command_test(NAME integration_wire
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_wire.py ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/wire
  LABELS integration NETNS TIMEOUT 300)
set_tests_properties(integration_wire PROPERTIES ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
ufm_test_alone(integration_wire)
