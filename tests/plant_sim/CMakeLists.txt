# Physics tests of the Bullet truth model (plant_sim/include/ufm/plant/bullet_plant.h). Each prints
# the figures it compares; run with `ctest -L plant -V`.
foreach(t IN ITEMS test_bullet_api test_bullet_modes test_bullet_energy_sag
                  test_bullet_carrier_hydro)
  ufm_check_test(NAME ${t} SOURCES ${t}.c LIBS ufm_plant m LABELS plant TIMEOUT 300)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/tests/fixtures)
  target_compile_definitions(${t} PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")
  set_target_properties(${t} PROPERTIES LINKER_LANGUAGE CXX)
endforeach()
# test_bullet_api counts allocations by interposing malloc, which the sanitizers also do.
if(UFM_SANITIZE)
  target_compile_definitions(test_bullet_api PRIVATE UFM_SANITIZED=1)
endif()

# The Bullet and AMM models under the same torque history agree within stated tolerances.
ufm_command_test(NAME model_agreement
  COMMAND ${UFM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_model_agreement.py $<TARGET_FILE:closedloop>
          $<TARGET_FILE:ufm_openloop> ${PROJECT_SOURCE_DIR}/config/ufm.ini ${CMAKE_CURRENT_BINARY_DIR}/agreement
  LABELS plant TIMEOUT 300)

ufm_check_test(NAME test_truth SOURCES test_truth.c LIBS ufm_plant m LABELS unit plant TIMEOUT 300)
target_compile_definitions(test_truth PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")
set_target_properties(test_truth PROPERTIES LINKER_LANGUAGE CXX)

ufm_check_test(NAME test_sensors SOURCES test_sensors.c LIBS ufm_plant LABELS unit plant)

# The tip impulse of [disturbance] on both models, against the work-energy theorem.
ufm_check_test(NAME test_tip_impulse SOURCES test_tip_impulse.c LIBS ufm_plant LABELS plant)
target_compile_definitions(test_tip_impulse PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")
set_target_properties(test_tip_impulse PROPERTIES LINKER_LANGUAGE CXX)

# The truth's quasi-steady tip deflection (w_qs) on both models.
ufm_check_test(NAME test_quasi_static SOURCES test_quasi_static.c LIBS ufm_plant LABELS plant)
target_compile_definitions(test_quasi_static PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")
set_target_properties(test_quasi_static PROPERTIES LINKER_LANGUAGE CXX)

# MuJoCo's model of the truth chain is the same chain (the reference of bench_plant_vs_mujoco).
ufm_check_test(NAME test_mujoco_chain SOURCES test_mujoco_chain.c LIBS ufm_mujoco_chain LABELS plant)
target_compile_definitions(test_mujoco_chain PRIVATE UFM_CONFIG_FILE="${PROJECT_SOURCE_DIR}/config/ufm.ini")
set_target_properties(test_mujoco_chain PROPERTIES LINKER_LANGUAGE CXX)
