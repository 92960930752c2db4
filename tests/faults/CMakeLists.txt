# The fault: transport end to end through the mailbox, on the loopback bus in a private network
# namespace (protocol/include/ufm/can_fault.h states each fault's behaviour).
ufm_check_test(NAME test_can_fault SOURCES test_can_fault.c LIBS ufm_protocol LABELS faults NETNS TIMEOUT 180)
