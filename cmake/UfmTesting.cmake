# Test and benchmark registration.
#
# Every test carries labels from this fixed set, so that `ctest -L plant` and friends select
# by concern; an unknown label is a configuration error, not a silently unselectable test.
# `python`: no compiled code of ours runs in the test (the sanitizer run leaves it out).
# `realtime`: the test runs loops against the host's clock (ufm_test_alone gives it): its
# outcome may depend on the scheduler, so coverage and mutation leave it out.
set(UFM_TEST_LABELS unit plant controller integration vcan timing faults python realtime)

function(_ufm_check_labels name)
  foreach(l IN LISTS ARGN)
    if(NOT l IN_LIST UFM_TEST_LABELS)
      message(FATAL_ERROR "test ${name}: unknown label '${l}' (known: ${UFM_TEST_LABELS})")
    endif()
  endforeach()
  if(NOT ARGN)
    message(FATAL_ERROR "test ${name}: give it at least one label")
  endif()
endfunction()

# The host's CPUs as a CTest resource (ctest --resource-spec-file build/cpus.json, which
# tools/test passes): each test takes one (UFM_CPU_ONE); a real-time test takes them all
# (ufm_test_alone: its loops, its recorder and lcm-logger beside nothing else of ours) and the
# vcan VM none (its guest has a CPU of its own, and the suite runs on beside it - a real-time
# test too, which is what a stress-ng of one CPU does to it).
cmake_host_system_information(RESULT UFM_N_CPUS QUERY NUMBER_OF_LOGICAL_CORES)
set(_cpus "")
foreach(i RANGE 1 ${UFM_N_CPUS})
  list(APPEND _cpus "{\"id\": \"${i}\", \"slots\": 1}")
endforeach()
list(JOIN _cpus ", " _cpus)
file(WRITE ${CMAKE_BINARY_DIR}/cpus.json
     "{\"version\": {\"major\": 1, \"minor\": 0}, \"local\": [{\"cpus\": [${_cpus}]}]}\n")
set(UFM_CPU_ONE "cpus:1")
set(UFM_CPU_ALL "${UFM_N_CPUS},cpus:1")

function(ufm_test_alone)
  set_tests_properties(${ARGN} PROPERTIES RESOURCE_GROUPS "${UFM_CPU_ALL}")
  foreach(t IN LISTS ARGN)
    set_property(TEST ${t} APPEND PROPERTY LABELS realtime)
  endforeach()
endfunction()

function(ufm_test_own_cpu)
  set_tests_properties(${ARGN} PROPERTIES RESOURCE_GROUPS "")
endfunction()

# The order on a fresh tree, before CTest has timings of its own (Testing/Temporary/
# CTestCostData.txt): the long tests first (COST, descending), so that the short ones fill in
# beside them rather than a long one starting last (robustness_faulty_bus, alone for 72 s, did).
# Seconds: the larger of ./tools/test's and ./tools/test-sanitize's on a 2-core VM at 30f3de4.
# vcan_vm's own COST (tests/vcan) puts the VM before everything.
set(UFM_TEST_SECONDS robustness_faulty_bus=72 peer_restart=31 timing_stall_injection=30 tune_quick=55
    closed_loop_jitter=24 integration_lockstep_loopback=23 timing_policy_virtual=22 closed_loop_command_loss=19
    robustness_faulty_bus_virtual=19 closed_loop_sensor_loss=17 test_model_codegen=17 estimate_divergence=16
    test_bullet_energy_sag=15 logger_stall=12 test_bullet_modes=12 tools_campaign=50)

function(_ufm_schedule name)
  foreach(entry IN LISTS UFM_TEST_SECONDS)
    if(entry MATCHES "^${name}=([0-9]+)$")
      set_tests_properties(${name} PROPERTIES COST ${CMAKE_MATCH_1})
    endif()
  endforeach()
endfunction()

# Tests that use LCM or the loopback CAN bus run with NETNS in a private network namespace
# (tools/netns-run), so their multicast stays on this machine and parallel tests cannot meet.
set(UFM_NETNS_RUN ${CMAKE_CURRENT_LIST_DIR}/../tools/netns-run)

# ufm_check_test(NAME <name> SOURCES <src...> [LIBS <lib...>] LABELS <label...> [TIMEOUT s] [NETNS])
# A C unit test built against libcheck and run by CTest.
function(ufm_check_test)
  cmake_parse_arguments(T "NETNS" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  _ufm_check_labels(${T_NAME} ${T_LABELS})
  add_executable(${T_NAME} ${T_SOURCES})
  ufm_target_defaults(${T_NAME})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} PkgConfig::CHECK)
  target_include_directories(${T_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests/fixtures) # ufm_check.h
  if(T_NETNS)
    add_test(NAME ${T_NAME} COMMAND ${UFM_NETNS_RUN} $<TARGET_FILE:${T_NAME}>)
  else()
    add_test(NAME ${T_NAME} COMMAND ${T_NAME})
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  # CK_FORK stays on: a crashing test case is reported as a failure, not a dead suite. A case
  # without its own timeout gets the test's (check's default, 4 s, is a host-speed verdict: a
  # loaded machine under the sanitizers ran past it), so only CTest's TIMEOUT bounds the run.
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       ENVIRONMENT "CK_VERBOSITY=normal;CK_DEFAULT_TIMEOUT=${T_TIMEOUT}"
                       RESOURCE_GROUPS "${UFM_CPU_ONE}")
  _ufm_schedule(${T_NAME})
endfunction()

# ufm_command_test(NAME <name> COMMAND <cmd...> LABELS <label...> [TIMEOUT s] [NETNS]
#                  [ENVIRONMENT <VAR=value...>])
# Any other test: a script or program whose exit status is the verdict.
function(ufm_command_test)
  cmake_parse_arguments(T "NETNS" "NAME;TIMEOUT" "COMMAND;LABELS;ENVIRONMENT" ${ARGN})
  _ufm_check_labels(${T_NAME} ${T_LABELS})
  if(T_NETNS)
    add_test(NAME ${T_NAME} COMMAND ${UFM_NETNS_RUN} ${T_COMMAND})
  else()
    add_test(NAME ${T_NAME} COMMAND ${T_COMMAND})
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       RESOURCE_GROUPS "${UFM_CPU_ONE}")
  if(T_ENVIRONMENT)
    set_tests_properties(${T_NAME} PROPERTIES ENVIRONMENT "${T_ENVIRONMENT}")
  endif()
  _ufm_schedule(${T_NAME})
endfunction()

# ufm_add_bench(<target> [ARGS ...]): a benchmark program that prints one JSON object per line,
# each with a "bench" key. tools/bench runs every registered one from <build>/benchmarks.list;
# benchmarks are never CTest tests (timing on a shared machine is not a pass/fail matter).
function(ufm_add_bench target)
  cmake_parse_arguments(B "" "" "ARGS" ${ARGN})
  string(JOIN " " args ${B_ARGS})
  set_property(GLOBAL APPEND PROPERTY UFM_BENCHES "$<TARGET_FILE:${target}> ${args}")
endfunction()

# ufm_add_bench_command(<command and arguments...>): a benchmark that is a script, not a target.
function(ufm_add_bench_command)
  string(JOIN " " cmd ${ARGN})
  set_property(GLOBAL APPEND PROPERTY UFM_BENCHES "${cmd}")
endfunction()

function(ufm_write_bench_list)
  get_property(benches GLOBAL PROPERTY UFM_BENCHES)
  string(JOIN "\n" content ${benches})
  file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/benchmarks.list CONTENT "${content}\n")
endfunction()
