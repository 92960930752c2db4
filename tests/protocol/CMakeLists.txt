ufm_check_test(NAME test_can_protocol SOURCES test_can_protocol.c LIBS ufm_protocol LABELS unit faults)
ufm_check_test(NAME test_can_watch SOURCES test_can_watch.c LIBS ufm_protocol LABELS unit faults)
ufm_check_test(NAME test_can_mem SOURCES test_can_mem.c LIBS ufm_protocol LABELS unit faults)
# A frame's bits on a classic CAN wire against a reference written another way.
ufm_check_test(NAME test_can_wire SOURCES test_can_wire.c LIBS ufm_protocol LABELS unit)

# The C codec and cantools' reading of the same DBC must produce the same bytes.
add_executable(can_encode_vectors can_encode_vectors.c)
ufm_target_defaults(can_encode_vectors)
target_link_libraries(can_encode_vectors PRIVATE ufm_protocol)
ufm_command_test(NAME test_can_dbc_agreement
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_can_dbc_agreement.py ${UFM_DBC} $<TARGET_FILE:can_encode_vectors>
  LABELS unit)

# The protocol's worst-case bus load at the default 1 kHz stays within the 50 % budget.
ufm_command_test(NAME test_can_bus_load
  COMMAND ${UFM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/busload.py --dbc ${UFM_DBC} --max 0.5
  LABELS unit)

ufm_check_test(NAME test_can_bus SOURCES test_can_bus.c LIBS ufm_protocol LABELS unit faults NETNS)
