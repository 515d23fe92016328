# A separate project that uses an installed urteleop through find_package (built by scripts/test).
cmake_minimum_required(VERSION 3.25)
project(urteleop_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(urteleop 0.1 REQUIRED)
# Every exported target is there, each simulator layer too.
foreach(target core math runtime kinematics config telemetry ur device sim sim_urscript sim_model
               sim_server teleop experiments)
  if(NOT TARGET urteleop::${target})
    message(FATAL_ERROR "the installed urteleop package does not export urteleop::${target}")
  endif()
endforeach()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE urteleop::core)
