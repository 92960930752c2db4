# The plant simulator (C++17): physics models apart from their transport, and the plant process.

# Bullet in double precision (SPEC section 4): the bullet-float64 module carries
# -DBT_USE_DOUBLE_PRECISION, which every translation unit that sees a Bullet header must share.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Bullet multibody truth model behind a plain C API (include/ufm/plant/bullet_plant.h). Only the
# parameter header of the model library is shared (ufm/params.h), so the truth model stays
# independent of the AMM model it checks.
add_library(ufm_plant_bullet STATIC
  src/bullet_plant.cpp
  src/chain_dampers.cpp
  src/eigen_solvers.cpp
  src/beam_modes.cpp)
target_include_directories(ufm_plant_bullet PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/model/include)
# Imported targets' include directories are SYSTEM: Bullet's and Eigen's warnings do not count.
target_link_libraries(ufm_plant_bullet PRIVATE PkgConfig::BULLET Eigen3::Eigen)
ufm_target_defaults(ufm_plant_bullet)
if(UFM_SANITIZE)
  # Eigen's eigensolvers (run once, at creation) as a library not ours, like Bullet: not
  # instrumented, at -O1 (the source's flags come last, so they win). Instrumented, this unit
  # took 152 s, the build's longest step. Eigen picks its allocator by __SANITIZE_ADDRESS__: this
  # unit must allocate as the instrumented ones do, which free what it returns.
  set_source_files_properties(src/eigen_solvers.cpp PROPERTIES
                              COMPILE_OPTIONS "-O1;-fno-sanitize=all;-DEIGEN_MALLOC_ALREADY_ALIGNED=0")
endif()
# The step's matrix loops vectorize at -O3 (2.3 % fewer instructions per step); without FMA or
# reassociation the results are bit-identical (docs/plant-vs-mujoco.md).
set_source_files_properties(src/bullet_plant.cpp PROPERTIES COMPILE_OPTIONS "-O3")
set_target_properties(ufm_plant_bullet PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Real-time factor of the truth model on the scenario's motion (tools/bench).
add_executable(bench_plant_rtf bench/bench_plant_rtf.c)
ufm_target_defaults(bench_plant_rtf)
target_link_libraries(bench_plant_rtf PRIVATE ufm_plant)
target_compile_definitions(bench_plant_rtf PRIVATE UFM_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/ufm.ini")
set_target_properties(bench_plant_rtf PROPERTIES LINKER_LANGUAGE CXX)
ufm_add_bench(bench_plant_rtf)

# MuJoCo as a reference engine, for benchmarks and tests only (the plant is Bullet): its library
# and headers from the PyPI wheel mujoco-core in .venv (tools/requirements.txt).
execute_process(COMMAND ${UFM_PYTHON} -c "import sysconfig; print(sysconfig.get_paths()['platlib'])"
                OUTPUT_VARIABLE _ufm_site OUTPUT_STRIP_TRAILING_WHITESPACE)
file(GLOB UFM_MUJOCO_LIB "${_ufm_site}/mujoco/libmujoco.so.*")
if(NOT UFM_MUJOCO_LIB OR NOT EXISTS "${_ufm_site}/mujoco/include/mujoco/mujoco.h")
  message(FATAL_ERROR "MuJoCo (mujoco-core) is not in ${_ufm_site}: run tools/bootstrap")
endif()
add_library(ufm_mujoco SHARED IMPORTED)
set_target_properties(ufm_mujoco PROPERTIES IMPORTED_LOCATION "${UFM_MUJOCO_LIB}"
                      INTERFACE_INCLUDE_DIRECTORIES "${_ufm_site}/mujoco/include")

# The truth chain as a MuJoCo model (MJCF) from its bodies and joints (ufm_bullet_get_chain), and
# the measurements made the same way on both engines.
add_library(ufm_mujoco_chain STATIC bench/mjcf_chain.c bench/chain_compare.c)
target_include_directories(ufm_mujoco_chain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/bench)
target_link_libraries(ufm_mujoco_chain PUBLIC ufm_plant ufm_mujoco m)
ufm_target_defaults(ufm_mujoco_chain)

# Our chain against MuJoCo's on the same bodies, one process, one core (tools/bench).
add_executable(bench_plant_vs_mujoco bench/bench_plant_vs_mujoco.c)
ufm_target_defaults(bench_plant_vs_mujoco)
target_link_libraries(bench_plant_vs_mujoco PRIVATE ufm_mujoco_chain)
target_compile_definitions(bench_plant_vs_mujoco PRIVATE
                           UFM_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/config/ufm.ini")
set_target_properties(bench_plant_vs_mujoco PROPERTIES LINKER_LANGUAGE CXX)
ufm_add_bench(bench_plant_vs_mujoco)

# --- The plant as the processes see it: either model + carrier + sensors, one C API. ---
# Each model is a backend behind one operations table (src/backend.hpp, docs/plant-backends.md).
add_library(ufm_plant STATIC src/plant.cpp src/backend_bullet.cpp src/backend_amm.cpp src/sensors.c src/truth.c)
target_include_directories(ufm_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ufm_plant PUBLIC ufm_plant_bullet ufm_model ufm_common)
ufm_target_defaults(ufm_plant)
set_target_properties(ufm_plant PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The node: an exchange period of the plant process on a given bus, telemetry and clock.
add_library(ufm_plant_node STATIC app/plant_node.cpp)
ufm_target_defaults(ufm_plant_node)
target_include_directories(ufm_plant_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/app)
target_link_libraries(ufm_plant_node PUBLIC ufm_plant ufm_protocol ufm_telemetry)

# The plant process: command line, real clock and transport around the node.
add_executable(ufm_plant_sim app/plant_main.cpp)
ufm_target_defaults(ufm_plant_sim)
target_link_libraries(ufm_plant_sim PRIVATE ufm_plant_node)
set_target_properties(ufm_plant_sim PROPERTIES OUTPUT_NAME ufm_plant)

# The open-loop runner: torque history in, state history out (CSV), to study the models alone.
add_executable(ufm_openloop app/openloop_main.cpp)
ufm_target_defaults(ufm_openloop)
target_link_libraries(ufm_openloop PRIVATE ufm_plant)
