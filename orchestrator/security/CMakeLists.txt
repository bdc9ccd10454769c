# `cdlab security init`: CA, identities, governance and permissions (openssl as a child).
add_library(cdlab_security STATIC src/security_init.cpp)
target_include_directories(cdlab_security PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_security PRIVATE cdlab_dds cdlab_process cdlab_options)
