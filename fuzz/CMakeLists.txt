# SPDX-License-Identifier: GPL-3.0-or-later
set(seeds ${PROJECT_SOURCE_DIR}/tests/fixtures/fuzz_corpus ${PROJECT_SOURCE_DIR}/tests/fixtures)
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_executable(ply_fuzz ply_fuzz.cc)
  target_compile_options(ply_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(ply_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_libraries(ply_fuzz PRIVATE sherd_common sherd_warnings)
  # New inputs go to the first folder (in the build tree); the seeds stay read-only.
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus)
  file(MAKE_DIRECTORY ${work})
  add_test(NAME ply_fuzz
           COMMAND ply_fuzz -max_total_time=45 -malloc_limit_mb=1024 -rss_limit_mb=2048 -timeout=10
                   -print_final_stats=1 ${work} ${seeds})
  set_tests_properties(ply_fuzz PROPERTIES LABELS "fuzz" TIMEOUT 300)
else()
  add_executable(ply_fuzz_replay ply_fuzz.cc replay_main.cc)
  target_link_libraries(ply_fuzz_replay PRIVATE sherd_common sherd_warnings)
  add_test(NAME ply_fuzz_replay COMMAND ply_fuzz_replay ${seeds})
  set_tests_properties(ply_fuzz_replay PROPERTIES LABELS "fuzz")
endif()
