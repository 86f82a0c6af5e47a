# SPDX-License-Identifier: GPL-3.0-or-later
# One fuzz target per reader of a user's file, each with its seeds under
# tests/fixtures/fuzz_corpus/NAME. Under Clang they are libFuzzer programs run for a short
# while by the tests; under GCC the same code replays the seeds (and their prefixes), so the
# corpus stays a regression test.
set(corpus ${PROJECT_SOURCE_DIR}/tests/fixtures/fuzz_corpus)
function(sherd_fuzz name seconds)
  cmake_parse_arguments(F "" "" "LIBS;SEEDS" ${ARGN})
  set(seeds ${corpus}/${name} ${F_SEEDS})
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    add_executable(${name}_fuzz ${name}_fuzz.cc)
    target_compile_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name}_fuzz PRIVATE ${F_LIBS} sherd_warnings)
    # New inputs go to the first folder (in the build tree); the seeds stay read-only.
    set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
    file(MAKE_DIRECTORY ${work})
    add_test(NAME ${name}_fuzz
             COMMAND ${name}_fuzz -max_total_time=${seconds} -malloc_limit_mb=1024 -rss_limit_mb=2048 -timeout=10
                     -print_final_stats=1 ${work} ${seeds})
    set_tests_properties(${name}_fuzz PROPERTIES LABELS "fuzz" TIMEOUT 300)
  else()
    add_executable(${name}_fuzz_replay ${name}_fuzz.cc replay_main.cc)
    target_link_libraries(${name}_fuzz_replay PRIVATE ${F_LIBS} sherd_warnings)
    add_test(NAME ${name}_fuzz_replay COMMAND ${name}_fuzz_replay ${seeds})
    set_tests_properties(${name}_fuzz_replay PROPERTIES LABELS "fuzz")
  endif()
endfunction()

# The PLY reader sees the most foreign files (every other tool's), so it gets the most time.
sherd_fuzz(ply 30 LIBS sherd_io SEEDS ${PROJECT_SOURCE_DIR}/tests/fixtures)
sherd_fuzz(calibration 10 LIBS sherd_sl)
sherd_fuzz(patterns 10 LIBS sherd_sl)
sherd_fuzz(transform 8 LIBS sherd_io)
sherd_fuzz(session 10 LIBS sherd_io)
if(SHERD_BUILD_DEVICE)
  sherd_fuzz(rig 15 LIBS sherd_device)
endif()
