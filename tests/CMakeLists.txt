# Tests mirror the tree. CTest labels: unit, sim, hil, bench, fuzz.
#
# omninav_add_test(<name> LABELS <labels...> SOURCES <files...> LIBS <targets...>)
# builds one GoogleTest executable and registers it as one CTest test.
function(omninav_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  omninav_target_defaults(${name})
  add_test(NAME ${name} COMMAND ${name} --gtest_brief=1)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  # Sanitizer builds (etc/dev/sanitize.sh) run 2-15x slower; ctest --timeout cannot raise a
  # TIMEOUT property, so the limit itself is scaled there.
  if(OMNINAV_SANITIZE)
    math(EXPR T_TIMEOUT "${T_TIMEOUT} * 5")
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
    ENVIRONMENT "OMNINAV_SOURCE_DIR=${PROJECT_SOURCE_DIR};OMNINAV_BUILD_DIR=${PROJECT_BINARY_DIR}")
endfunction()

add_subdirectory(drivers)
add_subdirectory(nav)
add_subdirectory(storage)
add_subdirectory(daemon)
add_subdirectory(systemd)
add_subdirectory(sim)
add_subdirectory(hil)
add_subdirectory(fuzz)
