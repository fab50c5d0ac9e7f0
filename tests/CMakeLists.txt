# Every tests/unit/test_NAME.c is one cmocka program and one ctest test "NAME",
# linked against the whole library.  Tests that need ../shared/data read the
# environment variable PARKE_SHARED_DATA and skip with a message without it.
# Benchmarks: tests/bench/bench-NAME.c, one program each in build/bin (run by
# `make bench` through tests/bench/run.sh, never by ctest).
file(GLOB bench_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench-*.c)
foreach(src ${bench_src})
  get_filename_component(prog ${src} NAME_WE)
  add_executable(${prog} ${src})
  target_link_libraries(${prog} PRIVATE parke_encoder)
  target_compile_definitions(${prog} PRIVATE PARKE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# Decoder fuzz target (tests/fuzz/fuzz_decoder.c): always built as a plain
# program that ctest runs over the seed corpus and over every crasher
# (tests/crashers/NAME.ERR.parke must end with error ERR); with -DPARKE_FUZZ=ON
# (clang, `make fuzz`) also as the libFuzzer binary fuzz_decoder_libfuzzer.
add_executable(fuzz_decoder fuzz/fuzz_decoder.c)
target_link_libraries(fuzz_decoder PRIVATE parke_decoder)
add_test(NAME fuzz_corpus COMMAND fuzz_decoder ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus)
set_tests_properties(fuzz_corpus PROPERTIES LABELS fuzz TIMEOUT 600)
file(GLOB crashers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/crashers/*.parke)
foreach(f ${crashers})
  get_filename_component(base ${f} NAME)
  string(REGEX MATCH "^(.*)\\.([a-z]+)\\.parke$" m ${base})
  add_test(NAME crasher_${CMAKE_MATCH_1} COMMAND fuzz_decoder --expect ${CMAKE_MATCH_2} ${f})
  set_tests_properties(crasher_${CMAKE_MATCH_1} PROPERTIES LABELS fuzz TIMEOUT 120)
endforeach()
if(PARKE_FUZZ)
  add_executable(fuzz_decoder_libfuzzer fuzz/fuzz_decoder.c)
  target_link_libraries(fuzz_decoder_libfuzzer PRIVATE parke_decoder)
  target_compile_definitions(fuzz_decoder_libfuzzer PRIVATE PARKE_LIBFUZZER=1)
  target_compile_options(fuzz_decoder_libfuzzer PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_decoder_libfuzzer PRIVATE -fsanitize=fuzzer)
endif()

# Conformance vectors: tests/conformance/NAME.parke decoded by parke-dec and
# compared frame by frame with NAME.md5 (ctest -L conformance).
file(GLOB vectors CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/conformance/*.parke)
foreach(v ${vectors})
  get_filename_component(name ${v} NAME_WE)
  get_filename_component(dir ${v} DIRECTORY)
  add_test(NAME conformance_${name}
           COMMAND ${CMAKE_BINARY_DIR}/bin/parke-dec ${v} --verify ${dir}/${name}.md5)
  set_tests_properties(conformance_${name} PROPERTIES LABELS conformance TIMEOUT 300)
endforeach()

if(NOT CMOCKA_FOUND)
  message(WARNING "cmocka not found: unit tests are not built (apt-get install libcmocka-dev)")
  return()
endif()
file(GLOB unit_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.c)
foreach(src ${unit_src})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^test_" "" short ${name})
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE parke_encoder PkgConfig::CMOCKA)
  target_compile_definitions(${name} PRIVATE
      PARKE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PARKE_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME ${short} COMMAND ${name})
  set_tests_properties(${short} PROPERTIES LABELS unit TIMEOUT 300
      ENVIRONMENT "PARKE_SHARED_DATA=${PARKE_SHARED_DATA};CMOCKA_MESSAGE_OUTPUT=stdout")
endforeach()
# Shell-driven tests (CLI behaviour, end to end): tests/cli/NAME.sh
file(GLOB cli_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(src ${cli_src})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME cli_${name} COMMAND bash ${src} ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(cli_${name} PROPERTIES LABELS cli TIMEOUT 600
      ENVIRONMENT "PARKE_SHARED_DATA=${PARKE_SHARED_DATA};PARKE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
