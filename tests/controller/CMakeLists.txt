# Tests of the pure control library (label: controller). fixture.c holds the closed-form rigid arm
# and the closed-loop runner several tests share.
add_library(ufm_ctl_test_fixture STATIC fixture.c)
ufm_target_defaults(ufm_ctl_test_fixture)
target_include_directories(ufm_ctl_test_fixture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ufm_ctl_test_fixture PUBLIC ufm_ctl)

ufm_check_test(NAME test_ctl_laws SOURCES test_ctl_laws.c LIBS ufm_ctl_test_fixture
               LABELS controller TIMEOUT 300)
target_include_directories(test_ctl_laws PRIVATE ${PROJECT_SOURCE_DIR}/controller/src) # ufm_obs_L
ufm_check_test(NAME test_ctl_numeric SOURCES test_ctl_numeric.c LIBS ufm_ctl_test_fixture
               LABELS controller unit)
ufm_check_test(NAME test_ctl_observer SOURCES test_ctl_observer.c LIBS ufm_ctl
               LABELS controller unit)
ufm_check_test(NAME test_supervisor SOURCES test_supervisor.c LIBS ufm_ctl LABELS controller unit)
ufm_check_test(NAME test_ctl_sta SOURCES test_ctl_sta.c LIBS ufm_ctl_test_fixture
               LABELS controller unit)
target_include_directories(test_ctl_sta PRIVATE ${PROJECT_SOURCE_DIR}/controller/src) # ufm_step_adapt
ufm_check_test(NAME test_ctl_guards SOURCES test_ctl_guards.c LIBS ufm_ctl_test_fixture
               LABELS controller faults TIMEOUT 300)
# Every heap call of the step's code resolves to the counting __wrap_* of the test.
target_link_options(test_ctl_guards PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc
                    -Wl,--wrap=realloc -Wl,--wrap=free)
ufm_check_test(NAME test_ctl_fast SOURCES test_ctl_fast.c LIBS ufm_ctl_test_fixture
               LABELS controller TIMEOUT 300)
# ... and the algebra of the private fast_mode.c (controller/src/step.h).
target_include_directories(test_ctl_fast PRIVATE ${PROJECT_SOURCE_DIR}/controller/src)
# Lost encoder samples: the observer predicts through them.
ufm_check_test(NAME test_ctl_loss SOURCES test_ctl_loss.c LIBS ufm_ctl_test_fixture
               LABELS controller faults TIMEOUT 120)
target_include_directories(test_ctl_loss PRIVATE ${PROJECT_SOURCE_DIR}/controller/src) # ufm_hist_slot
# Torque commands lost or late on their way to the plant: its echo corrects the observer.
ufm_check_test(NAME test_ctl_echo SOURCES test_ctl_echo.c LIBS ufm_ctl_test_fixture
               LABELS controller faults TIMEOUT 120)
# The controller's configuration loader (controller/app/ctl_config.c) on config/ufm.ini variants.
ufm_check_test(NAME test_ctl_config SOURCES test_ctl_config.c LIBS ufm_ctl_config LABELS controller unit)
target_compile_definitions(test_ctl_config PRIVATE UFM_CONFIG="${PROJECT_SOURCE_DIR}/config/ufm.ini")
# The per-cycle core against its header's contract, on the shipped configuration.
ufm_check_test(NAME test_ctl_core SOURCES test_ctl_core.c LIBS ufm_ctl_config LABELS controller unit)
target_compile_definitions(test_ctl_core PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")
