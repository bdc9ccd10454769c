# `cdlab dashboard`: the DDS feed of the live model and its HTTP server (Debian's
# cpp-httplib). A library of its own, so the pure model (../src) links neither DDS nor HTTP and
# only cdlab links the server.
add_library(cdlab_dashboard_server STATIC src/dashboard_feed.cpp src/dashboard_server.cpp)
target_include_directories(cdlab_dashboard_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_dashboard_server PUBLIC cdlab_dashboard cdlab_dds
                      PRIVATE cdlab_remote cdlab_process cdlab_config PkgConfig::HTTPLIB
                              Threads::Threads cdlab_options)
