# Interoperability (ctest -R interop): programs of another DDS implementation, eProsima Fast
# DDS (Debian libfastrtps-dev, fastddsgen; scripts/install-deps.sh installs them), generated
# at build time from cdlab's own idl/cdlab.idl, read and drive a run over loopback. DDS
# domain ids 170-173 (170 the hand-driven plant, 171 the observer, 172 the start gate, 173 the
# foreign-controller recipe of docs/INTEROP.md); 174-179 are free. Where Fast DDS or fastddsgen is missing the test says so and is skipped
# (exit 77); the IDL keyword check runs everywhere.

add_executable(interop_idl_keywords idl_keywords_test.cpp)
target_link_libraries(interop_idl_keywords PRIVATE GTest::gtest_main)
target_compile_definitions(interop_idl_keywords PRIVATE
                           CDLAB_IDL="${CMAKE_SOURCE_DIR}/idl/cdlab.idl")
add_test(NAME interop_idl_keywords COMMAND interop_idl_keywords)
set_tests_properties(interop_idl_keywords PROPERTIES LABELS unit)

find_package(fastcdr QUIET)
find_package(fastrtps QUIET)
find_program(CDLAB_FASTDDSGEN fastddsgen)
if(NOT fastrtps_FOUND OR NOT fastcdr_FOUND OR NOT CDLAB_FASTDDSGEN)
  set(missing "")
  if(NOT fastrtps_FOUND OR NOT fastcdr_FOUND)
    list(APPEND missing "libfastrtps-dev")
  endif()
  if(NOT CDLAB_FASTDDSGEN)
    list(APPEND missing "fastddsgen")
  endif()
  string(REPLACE ";" ", " missing "${missing}")
  message(STATUS "interop: Fast DDS test skipped (missing ${missing}; scripts/install-deps.sh)")
  add_test(NAME interop_fastdds
           COMMAND sh -c "echo 'interop_fastdds skipped: ${missing} not installed (scripts/install-deps.sh installs them)'; exit 77")
  set_tests_properties(interop_fastdds PROPERTIES SKIP_RETURN_CODE 77 LABELS integration)
  return()
endif()

# fastddsgen writes cdlab.h, cdlab.cxx, cdlabPubSubTypes.{h,cxx} from the IDL, into the build
# tree only (never beside the IDL, never committed).
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/fastdds_gen)
set(gen_sources ${gen_dir}/cdlab.cxx ${gen_dir}/cdlabPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${gen_sources} ${gen_dir}/cdlab.h ${gen_dir}/cdlabPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${CDLAB_FASTDDSGEN} -replace -d ${gen_dir} ${CMAKE_SOURCE_DIR}/idl/cdlab.idl
  DEPENDS ${CMAKE_SOURCE_DIR}/idl/cdlab.idl
  COMMENT "fastddsgen: Fast DDS types from idl/cdlab.idl"
  VERBATIM)

add_executable(cdlab-fastdds-peer fastdds_peer.cpp ${gen_sources})
target_include_directories(cdlab-fastdds-peer PRIVATE ${gen_dir})
target_link_libraries(cdlab-fastdds-peer PRIVATE fastrtps fastcdr tomlplusplus::tomlplusplus)
# Generated code is not ours to keep warning-free.
set_source_files_properties(${gen_sources} PROPERTIES COMPILE_OPTIONS "-w")
set_target_properties(cdlab-fastdds-peer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_executable(interop_fastdds interop_test.cpp)
target_include_directories(interop_fastdds PRIVATE ${CMAKE_SOURCE_DIR}/tests/integration)
target_link_libraries(interop_fastdds PRIVATE cdlab_process cdlab_dds cdlab_plant_setup cdlab_config
                      SQLite::SQLite3 nlohmann_json::nlohmann_json GTest::gtest_main cdlab_options)
target_compile_definitions(interop_fastdds PRIVATE CDLAB_TEST_DOMAIN=170
                           CDLAB_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           CDLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                           CDLAB_INTEROP_DOC="${CMAKE_SOURCE_DIR}/docs/INTEROP.md")
add_dependencies(interop_fastdds cdlab-fastdds-peer cdlab cdlab-plant cdlab-identifier
                 cdlab-controller)
add_test(NAME interop_fastdds COMMAND interop_fastdds)
set_tests_properties(interop_fastdds PROPERTIES TIMEOUT 300 LABELS integration)
