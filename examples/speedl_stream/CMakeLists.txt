# A separate project that uses an installed urteleop through find_package (built and run by
# scripts/examples, which scripts/test calls).
cmake_minimum_required(VERSION 3.25)
project(urteleop_speedl_stream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(urteleop 0.1 REQUIRED)
add_executable(speedl_stream main.cpp)
target_link_libraries(speedl_stream PRIVATE urteleop::ur urteleop::sim)  # just the layers it uses
