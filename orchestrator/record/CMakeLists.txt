# The run record (run.sqlite) and the JSON of models and designs the live run writes into it.
# No DDS: the live run converts samples before they get here.
add_library(cdlab_record STATIC src/run_record.cpp src/json_codecs.cpp src/run_record_reader.cpp)
target_include_directories(cdlab_record PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_record PUBLIC cdlab_core cdlab_experiment nlohmann_json::nlohmann_json SQLite::SQLite3
                      PRIVATE cdlab_options)
