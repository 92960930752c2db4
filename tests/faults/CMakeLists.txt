# The fault: transport end to end through the mailbox, on the loopback bus in a private network
# namespace (protocol/include/ufm/can_fault.h states each fault's behaviour).
ufm_check_test(NAME test_can_fault SOURCES test_can_fault.c LIBS ufm_protocol LABELS faults NETNS TIMEOUT 180)
# Each fault's draws, exactly, against a reference of ufm/can_fault.h on the in-memory wire in
# virtual time; the generator against splitmix64's published sequence.
ufm_check_test(NAME test_can_fault_model SOURCES test_can_fault_model.c LIBS ufm_protocol LABELS unit faults)
# A peer process killed and restarted, in real time on the loopback bus with the AMM plant: the
# plant, then the controller, each SIGKILLed and started again (check_peer_restart.py says what
# is checked). Alone: two real-time loops and the recorder must not share 2 cores with other tests.
ufm_command_test(NAME peer_restart
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_peer_restart.py ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/peer_restart
  LABELS faults integration NETNS TIMEOUT 180)
set_tests_properties(peer_restart PROPERTIES ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
ufm_test_alone(peer_restart)
# A diverging estimate (the controller's carrier model off by 0.8 rad) fails safe, loudly.
ufm_command_test(NAME estimate_divergence
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_estimate.py ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/estimate
  LABELS faults integration NETNS TIMEOUT 180
  ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
# Torque commands lost on the way to the plant: its brakes, and the controller told by its status.
ufm_command_test(NAME plant_braked
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_plant_braked.py ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/plant_braked
  LABELS faults integration NETNS TIMEOUT 120)
set_tests_properties(plant_braked PROPERTIES ENVIRONMENT "PYTHONPATH=${UFM_LCM_PYTHONPATH}")
ufm_test_alone(plant_braked)
