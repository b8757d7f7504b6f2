# Configures and builds the libFuzzer targets in a separate clang tree (run by CTest's fuzz_build).
# cmake -DSRC=... -DTREE=... -DCXX=clang++ -DCC=clang -DTARGETS="a;b" -P build_fuzz_tree.cmake
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${TREE} -G Ninja
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_C_COMPILER=${CC}
  -DOMNINAV_FUZZ=ON -DOMNINAV_WERROR=OFF
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the clang fuzz tree failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${TREE} --target ${TARGETS} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the fuzzers failed")
endif()
