# The shared model library (pure C11, no allocation): one derivation of eq. (19) for the plant's
# AMM model and the controller's slow terms, and the reference trajectory both sides follow. The generated code in generated/ comes from
# derive/derive_amm.py and is committed; tests/model/test_model_codegen regenerates it into a
# temporary directory and fails on any difference (the derivation takes about 10 s, too long for
# every build).
add_library(ufm_model STATIC
  src/model_status.c
  src/modes.c
  src/carrier.c
  src/hydro.c
  src/amm.c
  src/reference.c
  generated/ufm_amm_gen.c)
target_include_directories(ufm_model PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_CURRENT_SOURCE_DIR}/generated)
ufm_target_defaults(ufm_model)
find_library(UFM_LIBM m)
if(UFM_LIBM)
  target_link_libraries(ufm_model PUBLIC ${UFM_LIBM})
endif()
set_target_properties(ufm_model PROPERTIES POSITION_INDEPENDENT_CODE ON)
set(UFM_MODEL_DERIVE_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/derive/derive_amm.py CACHE INTERNAL "")
set(UFM_MODEL_GENERATED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/generated CACHE INTERNAL "")

# Benchmark: real-time factor of the AMM plant on the paper's scenario (tools/bench runs it).
add_executable(bench_amm_rtf bench/bench_amm_rtf.c)
ufm_target_defaults(bench_amm_rtf)
target_include_directories(bench_amm_rtf PRIVATE ${PROJECT_SOURCE_DIR}/tests/fixtures)
target_link_libraries(bench_amm_rtf PRIVATE ufm_model)
ufm_add_bench(bench_amm_rtf)
