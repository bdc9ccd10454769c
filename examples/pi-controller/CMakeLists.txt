# A user's controller, built outside the cdlab tree against the installed SDK:
#   cmake -S examples/pi-controller -B build-pi -DCMAKE_PREFIX_PATH=/path/to/cdlab/prefix
#   cmake --build build-pi
cmake_minimum_required(VERSION 3.25)
project(pi_controller LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(cdlab 0.2 REQUIRED)

add_executable(pi-controller pi_controller.cpp)
target_link_libraries(pi-controller PRIVATE cdlab::controller_sdk)
