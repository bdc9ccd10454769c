# The live dashboard's pure part (docs/DESIGN.md "Dashboard"): the bounded,
# decimating model of a run, its JSON, and the checks of the page's requests. No DDS and no
# HTTP: the node (server/, `cdlab dashboard`) feeds and serves it.
add_library(cdlab_dashboard STATIC src/live_model.cpp src/json_text.cpp src/requests.cpp)
target_include_directories(cdlab_dashboard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_dashboard PUBLIC nlohmann_json::nlohmann_json PRIVATE cdlab_options)

# The page: static files, no build step. In the build tree they land where an install puts
# them relative to the executables (build/bin/../share/cdlab/dashboard), so `cdlab dashboard`
# finds them the same way in both.
add_custom_target(cdlab_dashboard_web ALL
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/web
          ${CMAKE_BINARY_DIR}/share/cdlab/dashboard
  COMMENT "dashboard page -> share/cdlab/dashboard")
install(DIRECTORY web/ DESTINATION share/cdlab/dashboard)

add_subdirectory(server)
