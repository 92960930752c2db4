# The CAN protocol: ufm.dbc is the one definition. The build generates the pack/unpack code
# (cantools) and the signal limits from it; can_protocol.c adds physical units, clamping,
# counters and CRC on top.
set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(dbc ${CMAKE_CURRENT_SOURCE_DIR}/ufm.dbc)
add_custom_command(
  OUTPUT ${gen}/ufm_can.c ${gen}/ufm_can.h ${gen}/ufm_can_limits.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}
  COMMAND ${UFM_PYTHON} -m cantools generate_c_source --use-round --database-name ufm_can -o ${gen} ${dbc}
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/gen_can_limits.py ${dbc} ${gen}/ufm_can_limits.h
  DEPENDS ${dbc} ${CMAKE_CURRENT_SOURCE_DIR}/gen_can_limits.py
  COMMENT "cantools: C codec from ufm.dbc"
  VERBATIM)
set_source_files_properties(${gen}/ufm_can.c PROPERTIES COMPILE_OPTIONS "-w")

add_library(ufm_protocol STATIC src/can_protocol.c src/can_bus.c src/can_socket.c src/can_mailbox.c ${gen}/ufm_can.c ${gen}/ufm_can_limits.h)
# The fault: transport (fault injection behind the same interface; ufm/can_fault.h).
target_sources(ufm_protocol PRIVATE src/can_fault.c)
# Counters to fault reports (ufm/can_watch.h), used by both processes.
target_sources(ufm_protocol PRIVATE src/can_watch.c)
# The in-memory wire for virtual-time tests of two nodes in one process (ufm/can_mem.h).
target_sources(ufm_protocol PRIVATE src/can_mem.c)
# A classic CAN bus's wire time: a frame's bits with stuffing (ufm/can_wire.h).
target_sources(ufm_protocol PRIVATE src/can_wire.c)
ufm_target_defaults(ufm_protocol)
target_include_directories(ufm_protocol PUBLIC include PRIVATE ${gen})
target_link_libraries(ufm_protocol PUBLIC ufm_clock m)
set_target_properties(ufm_protocol PROPERTIES POSITION_INDEPENDENT_CODE ON)
set(UFM_DBC ${dbc} CACHE INTERNAL "the CAN protocol definition")
