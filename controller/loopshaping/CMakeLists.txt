# Spatial-frequency loop-shaping controller (Stewart, Gorinevsky & Dumont 2003 in spirit; the
# rule is in include/cdlab/loopshaping/loopshaping_controller.hpp). Written only against the
# plug-in SDK: it links cdlab_core and Eigen and nothing else of cdlab (cdlab_options carries
# the project's warning flags only and is used when it exists).
add_library(cdlab_loopshaping STATIC
  src/settings.cpp
  src/design.cpp
  src/loopshaping_controller.cpp)
target_include_directories(cdlab_loopshaping PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_loopshaping PUBLIC cdlab_core Eigen3::Eigen)
if(TARGET cdlab_options)
  target_link_libraries(cdlab_loopshaping PRIVATE cdlab_options)
endif()
set_target_properties(cdlab_loopshaping PROPERTIES POSITION_INDEPENDENT_CODE ON)
