# Shared numerics (docs/DESIGN.md §3, §4, §7): structures, pseudo-SVD, constraints, disturbances,
# statistics. Pure C++/Eigen; no DDS include.
add_library(cdlab_core STATIC
  src/structure.cpp
  src/pseudo_svd.cpp
  src/constraints.cpp
  src/disturbance.cpp
  src/statistics.cpp
  src/fopdt.cpp
  src/process_model.cpp
  src/modal_basis.cpp
  src/settings_table.cpp
  src/key_decl.cpp
  src/design_report.cpp
  src/controller_registry.cpp
  src/seed.cpp
  src/text_format.cpp
  src/ownership_timeline.cpp)
target_include_directories(cdlab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_core PUBLIC Eigen3::Eigen PRIVATE PkgConfig::FFTW3 Boost::headers cdlab_options)
set_target_properties(cdlab_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
