cmake_minimum_required(VERSION 3.25)
project(wavelod VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Wavelet-based level of detail: an off-line cooker and a lean runtime")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(WAVELOD_BUILD_TESTS "Build the unit, corpus and CLI tests" ON)
option(WAVELOD_BUILD_BENCH "Build the benchmarks" ON)
option(WAVELOD_ASAN_TESTS "Also build the bad-input corpus test under AddressSanitizer" ON)
option(WAVELOD_BUILD_SAMPLES "Build the Vulkan sample renderer and its frame tests" ON)

# Warnings apply to our targets only, through this interface library.
add_library(wavelod_warnings INTERFACE)
target_compile_options(wavelod_warnings INTERFACE -Wall -Wextra -Wshadow -Wnon-virtual-dtor
                       -Wno-missing-field-initializers)

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(TinyGLTF REQUIRED)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(WavelodCook)

add_subdirectory(runtime)
add_subdirectory(cooker)
if(WAVELOD_BUILD_SAMPLES)
  add_subdirectory(samples)
endif()

if(WAVELOD_BUILD_TESTS)
  find_package(doctest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()

if(WAVELOD_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Installation: the runtime (headers, static library) as a CMake package, so that an engine does
# find_package(wavelod) and links wavelod::runtime; the cooker as wavelod::cooker with the
# wavelod_cook() function, so that its build can cook assets.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(WAVELOD_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/wavelod)
install(TARGETS wavelod_runtime EXPORT wavelodTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY runtime/include/wavelod DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set_target_properties(wavelod PROPERTIES EXPORT_NAME cooker)
install(TARGETS wavelod EXPORT wavelodTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT wavelodTargets NAMESPACE wavelod:: DESTINATION ${WAVELOD_CMAKE_DIR})
configure_package_config_file(cmake/wavelodConfig.cmake.in ${PROJECT_BINARY_DIR}/wavelodConfig.cmake
                              INSTALL_DESTINATION ${WAVELOD_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/wavelodConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/wavelodConfig.cmake ${PROJECT_BINARY_DIR}/wavelodConfigVersion.cmake
              cmake/WavelodCook.cmake DESTINATION ${WAVELOD_CMAKE_DIR})
