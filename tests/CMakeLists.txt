# Every test of the project, registered with CTest and labelled (see cmake/UfmTesting.cmake).
add_subdirectory(lcmtypes)
add_subdirectory(model)
add_subdirectory(common)
add_subdirectory(protocol)
add_subdirectory(controller)
add_subdirectory(vcan)
add_subdirectory(plant_sim)
add_subdirectory(integration)
add_subdirectory(closedloop)
if(UFM_FUZZ)
  add_subdirectory(fuzz)   # libFuzzer targets: tools/fuzz
endif()
add_subdirectory(timing)
