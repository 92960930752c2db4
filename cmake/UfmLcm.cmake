# LCM type generation (SPEC section 7: Debian's lcm-gen 1.3.1 has no CMake package, fails when its
# output directory is missing, and the PyPI lcm package shadows it with a shim in .venv/bin, so it is
# looked up in /usr/bin first).
find_program(LCM_GEN lcm-gen PATHS /usr/bin NO_DEFAULT_PATH)
find_program(LCM_GEN lcm-gen)
if(NOT LCM_GEN)
  message(FATAL_ERROR "lcm-gen not found (apt-get install liblcm-bin, or run ./tools/bootstrap)")
endif()
# The Python modules come from the lcm-gen of the pinned PyPI lcm (tools/requirements.txt), the
# version of the Python runtime that decodes them: it writes each field's type and dimensions into
# the class, from which tools/lcmtable.py reads a whole log at once.
find_program(LCM_GEN_PY lcm-gen PATHS ${CMAKE_SOURCE_DIR}/.venv/bin NO_DEFAULT_PATH)
if(NOT LCM_GEN_PY)
  message(WARNING "no .venv/bin/lcm-gen (run ./tools/bootstrap): the Python types come from ${LCM_GEN}, "
                  "without the reflection tools/analyze.py needs")
  set(LCM_GEN_PY ${LCM_GEN})
endif()
find_package(Java 17 COMPONENTS Development)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)

# ufm_lcm_types(TARGET <lib> PACKAGE <pkg> FILES <x.lcm...>)
# One struct per file, named after it (foo_t.lcm holds struct foo_t). Generates, at build time:
#   - a static C library <lib> (no pub/sub wrappers: publishing goes through our own
#     non-real-time thread, and the generated _publish allocates),
#   - Python modules in <build>/lcmtypes/python/<pkg>/ for tools/ and the tests,
#   - <build>/lcmtypes/<lib>.jar with the Java classes, for lcm-spy (if a JDK is present).
function(ufm_lcm_types)
  cmake_parse_arguments(L "" "TARGET;PACKAGE" "FILES" ${ARGN})
  set(cdir ${CMAKE_CURRENT_BINARY_DIR}/c)
  set(pdir ${CMAKE_CURRENT_BINARY_DIR}/python)
  set(jdir ${CMAKE_CURRENT_BINARY_DIR}/java)
  set(csrc "")
  set(chdr "")
  set(pys "")
  set(javas "")
  set(lcms "")
  foreach(f IN LISTS L_FILES)
    get_filename_component(abs ${f} ABSOLUTE)
    get_filename_component(stem ${f} NAME_WE)
    list(APPEND lcms ${abs})
    list(APPEND csrc ${cdir}/${L_PACKAGE}_${stem}.c)
    list(APPEND chdr ${cdir}/${L_PACKAGE}_${stem}.h)
    list(APPEND pys ${pdir}/${L_PACKAGE}/${stem}.py)
    list(APPEND javas ${jdir}/${L_PACKAGE}/${stem}.java)
  endforeach()

  # All files in one call: a type that nests another needs both in view.
  add_custom_command(
    OUTPUT ${csrc} ${chdr}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${cdir}
    COMMAND ${LCM_GEN} -c --c-no-pubsub --c-cpath ${cdir} --c-hpath ${cdir} ${lcms}
    DEPENDS ${lcms}
    COMMENT "lcm-gen (C): ${L_PACKAGE}"
    VERBATIM)
  add_library(${L_TARGET} STATIC ${csrc})
  target_include_directories(${L_TARGET} PUBLIC ${cdir})
  target_link_libraries(${L_TARGET} PUBLIC PkgConfig::LCM)
  set_target_properties(${L_TARGET} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # Generated code is not ours to lint; it is kept honest by the round-trip tests instead.
  set_source_files_properties(${csrc} PROPERTIES COMPILE_OPTIONS "-w")

  add_custom_command(
    OUTPUT ${pys}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${pdir}
    COMMAND ${LCM_GEN_PY} -p --ppath ${pdir} ${lcms}
    DEPENDS ${lcms}
    COMMENT "lcm-gen (Python): ${L_PACKAGE}"
    VERBATIM)
  add_custom_target(${L_TARGET}_python ALL DEPENDS ${pys})
  set(UFM_LCM_PYTHONPATH ${pdir} PARENT_SCOPE)

  if(Java_FOUND AND LCM_JAR)
    include(UseJava)
    set(jar ${CMAKE_CURRENT_BINARY_DIR}/${L_TARGET}.jar)
    set(classes ${CMAKE_CURRENT_BINARY_DIR}/classes)
    add_custom_command(
      OUTPUT ${jar}
      COMMAND ${CMAKE_COMMAND} -E rm -rf ${jdir} ${classes}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${jdir} ${classes}
      COMMAND ${LCM_GEN} -j --jpath ${jdir} ${lcms}
      COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -encoding UTF-8 -cp ${LCM_JAR} -d ${classes} ${javas}
      COMMAND ${Java_JAR_EXECUTABLE} cf ${jar} -C ${classes} .
      DEPENDS ${lcms}
      COMMENT "lcm-gen (Java) + jar: ${L_TARGET}.jar"
      VERBATIM)
    add_custom_target(${L_TARGET}_jar ALL DEPENDS ${jar})
    set(UFM_LCM_JAR ${jar} PARENT_SCOPE)
  else()
    message(WARNING "no JDK or lcm.jar: the Java types for lcm-spy are not built")
  endif()
endfunction()
