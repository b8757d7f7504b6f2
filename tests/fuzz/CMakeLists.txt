# tests/fuzz: libFuzzer targets for every parser that takes outside input.
#
# With -DOMNINAV_FUZZ=ON (clang) the targets are built here with -fsanitize=fuzzer and their
# libraries get coverage instrumentation. In the ordinary (gcc) build, when clang is installed,
# CTest builds them in a separate clang tree (build/fuzz-clang, fixture fuzz_build) and runs each
# for a bounded time (label fuzz), so CI fuzzes without a second configure step.
#
# omninav_add_fuzzer(<name> SOURCES <files> LIBS <libs> SEEDS <files or dirs> [SECONDS n])
set(OMNINAV_FUZZERS "" CACHE INTERNAL "")
function(omninav_add_fuzzer name)
  cmake_parse_arguments(F "" "SECONDS" "SOURCES;LIBS;SEEDS" ${ARGN})
  if(NOT F_SECONDS)
    set(F_SECONDS 20)
  endif()
  if(OMNINAV_FUZZ)
    add_executable(${name} ${F_SOURCES})
    target_link_libraries(${name} PRIVATE ${F_LIBS})
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    foreach(lib ${F_LIBS})
      if(TARGET ${lib})
        get_target_property(type ${lib} TYPE)
        if(NOT type STREQUAL "INTERFACE_LIBRARY" AND NOT type STREQUAL "UNKNOWN_LIBRARY"
           AND NOT type STREQUAL "SHARED_LIBRARY")
          get_target_property(imported ${lib} IMPORTED)
          if(NOT imported)
            target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
          endif()
        endif()
      endif()
    endforeach()
    omninav_target_defaults(${name})
    add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh
      $<TARGET_FILE:${name}> ${F_SECONDS} ${F_SEEDS})
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 600)
  elseif(OMNINAV_FUZZ_CLANG_TREE)
    add_test(NAME ${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh
      ${OMNINAV_FUZZ_CLANG_TREE}/bin/${name} ${F_SECONDS} ${F_SEEDS})
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 600 FIXTURES_REQUIRED fuzz_build)
  endif()
  set(OMNINAV_FUZZERS ${OMNINAV_FUZZERS} ${name} CACHE INTERNAL "")
endfunction()

if(NOT OMNINAV_FUZZ)
  find_program(OMNINAV_CLANGXX clang++)
  find_program(OMNINAV_CLANG clang)
  if(OMNINAV_CLANGXX AND OMNINAV_CLANG)
    set(OMNINAV_FUZZ_CLANG_TREE ${PROJECT_BINARY_DIR}/fuzz-clang)
  endif()
endif()

omninav_add_fuzzer(fuzz_protocol SOURCES fuzz_protocol.cpp LIBS omninav_protocol
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/protocol)
omninav_add_fuzzer(fuzz_config SOURCES fuzz_config.cpp LIBS omninav_config
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/config ${PROJECT_SOURCE_DIR}/etc/omninav.toml
  ${PROJECT_SOURCE_DIR}/etc/omninav-sim.toml)

# mission: the world file parser and the map file's blob decoders.
omninav_add_fuzzer(fuzz_world SOURCES fuzz_world.cpp LIBS omninav_sim_world
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/world)
# fuzz_map_blob (fuzz_map_blob.cpp, seeds corpus/map_blob) is not registered yet: within seconds
# it found that storage's DecodeDescriptors accepts rows = 4395513236313604097 with a 512-byte
# blob (rows * 128 * 4 wraps to 512 in uint64) and returns a 1-row matrix. Reproducer:
# crashers/map_blob-descriptor-rows-overflow. Register it once storage checks the multiplication:
#   omninav_add_fuzzer(fuzz_map_blob SOURCES fuzz_map_blob.cpp LIBS omninav_storage
#     SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/map_blob)

# Other modules add their fuzzers above this line.

if(OMNINAV_FUZZ_CLANG_TREE AND OMNINAV_FUZZERS)
  add_test(NAME fuzz_build COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}
    -DTREE=${OMNINAV_FUZZ_CLANG_TREE} -DCXX=${OMNINAV_CLANGXX} -DCC=${OMNINAV_CLANG}
    "-DTARGETS=${OMNINAV_FUZZERS}" -P ${CMAKE_CURRENT_SOURCE_DIR}/build_fuzz_tree.cmake)
  set_tests_properties(fuzz_build PROPERTIES LABELS fuzz TIMEOUT 1500 FIXTURES_SETUP fuzz_build)
endif()
