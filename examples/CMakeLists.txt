# Small programs built against the *installed* ibl package:
#   cmake --install build --prefix /tmp/ibl-prefix
#   cmake -S examples -B /tmp/ex -DCMAKE_PREFIX_PATH=/tmp/ibl-prefix && cmake --build /tmp/ex
cmake_minimum_required(VERSION 3.25)
project(ibl_examples LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(ibl CONFIG REQUIRED)
add_executable(probe_to_cube probe_to_cube.cpp)
target_link_libraries(probe_to_cube PRIVATE ibl::ibl)
add_executable(sun_energy sun_energy.cpp)
target_link_libraries(sun_energy PRIVATE ibl::core)  # no I/O: the core library alone
