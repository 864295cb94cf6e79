# A tiny outside project: finds the installed efio and compiles against its headers.
cmake_minimum_required(VERSION 3.21)
project(efio_consumer LANGUAGES CXX)
find_package(efio CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE efio::core)
