# SVD controller (docs/DESIGN.md §5, paper Eqs. 6-11, 17, 18): robust IMC-PID design per confident
# direction and the sampled runtime. Pure library: Eigen + Boost.Math, no DDS include.
add_library(cdlab_svd STATIC
  src/settings.cpp
  src/mu.cpp
  src/imc_pid.cpp
  src/robustness.cpp
  src/design.cpp
  src/svd_controller.cpp)
target_include_directories(cdlab_svd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cdlab_svd PUBLIC cdlab_core Eigen3::Eigen PRIVATE Boost::headers cdlab_options)
set_target_properties(cdlab_svd PROPERTIES POSITION_INDEPENDENT_CODE ON)
