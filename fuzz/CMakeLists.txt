# Fuzz targets (docs/FUZZING.md): one per entry point that takes untrusted input. Every build
# compiles each target against replay_main.cpp and replays its corpus (tests/fuzz/corpus/) as a
# unit test; with CDLAB_FUZZ (clang only) the same sources also become libFuzzer binaries, and
# every cdlab library is built with coverage instrumentation and ASan + UBSan so the fuzzer sees
# (and trips on) the code under test, not only the target.

set(fuzz_scenario_libs cdlab_config cdlab_controllers)
set(fuzz_command_libs cdlab_plant)
set(fuzz_model_libs cdlab_dds cdlab_controllers)
set(cdlab_fuzz_targets fuzz_scenario fuzz_command fuzz_model)

if(CDLAB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CDLAB_FUZZ needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}; "
                        "configure with CC=clang CXX=clang++")
  endif()
  # UB aborts instead of printing and going on, so the fuzzer records it as a crash.
  target_compile_options(cdlab_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
                                                 -fno-sanitize-recover=undefined
                                                 -fno-omit-frame-pointer)
  target_link_options(cdlab_options INTERFACE -fsanitize=address,undefined)
endif()

foreach(t IN LISTS cdlab_fuzz_targets)
  # A development build that skips a folder (CDLAB_SKIP) has no target needing it.
  set(missing "")
  foreach(lib IN LISTS ${t}_libs)
    if(NOT TARGET ${lib})
      list(APPEND missing ${lib})
    endif()
  endforeach()
  if(missing)
    continue()
  endif()
  if(CDLAB_FUZZ)
    add_executable(${t} ${t}.cpp)
    target_link_libraries(${t} PRIVATE ${${t}_libs} cdlab_options)
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  endif()
  if(CDLAB_BUILD_TESTS)
    add_executable(${t}_replay ${t}.cpp replay_main.cpp)
    target_link_libraries(${t}_replay PRIVATE ${${t}_libs} cdlab_options)
    string(REPLACE "fuzz_" "" short ${t})
    add_test(NAME fuzz_replay_${short}
             COMMAND ${t}_replay ${CMAKE_SOURCE_DIR}/tests/fuzz/corpus/${t})
    set_tests_properties(fuzz_replay_${short} PROPERTIES LABELS unit TIMEOUT 300)
  endif()
endforeach()
