# A game engine's view of wavelod: find the installed package, link the runtime, cook an asset as
# a build step with the installed cooker. Built by tests/consumer_test.sh against an install.
cmake_minimum_required(VERSION 3.25)
project(wavelod_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(wavelod 0.1 REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE wavelod::runtime)

wavelod_cook(TARGET cooked INPUT ${MESH} OUTPUT ${CMAKE_BINARY_DIR}/mesh.wlod OPTIONS --levels 2)
