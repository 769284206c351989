# The runtime library engines link: standard library only, no exceptions across its API.
set(WAVELOD_RUNTIME_SOURCES src/asset.cpp src/codec.cpp src/lod.cpp src/subdivision.cpp)

# `name` is the library; the cooker links it (closed-loop coding) and reaches its internal headers
# in src/ through the include directory below, which is not installed.
function(wavelod_runtime_library name)
  add_library(${name} STATIC ${WAVELOD_RUNTIME_SOURCES})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                             $<INSTALL_INTERFACE:include>)
  target_link_libraries(${name} PRIVATE $<BUILD_INTERFACE:wavelod_warnings>)
  # Reconstruction must be bit-exact between the cooker and every build of the runtime: no fused
  # multiply-adds. Not exported: the cooker, which compiles the header-inline parts too, asks for it
  # itself (cooker/CMakeLists.txt).
  target_compile_options(${name} PRIVATE -ffp-contract=off)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

wavelod_runtime_library(wavelod_runtime)
set_target_properties(wavelod_runtime PROPERTIES EXPORT_NAME runtime OUTPUT_NAME wavelod_runtime)
add_library(wavelod::runtime ALIAS wavelod_runtime)

add_library(wavelod_runtime_internal INTERFACE)
target_include_directories(wavelod_runtime_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)

if(WAVELOD_ASAN_TESTS)
  wavelod_runtime_library(wavelod_runtime_asan)
  # float-cast-overflow by name: GCC's "undefined" leaves it out (see cooker/CMakeLists.txt).
  target_compile_options(wavelod_runtime_asan PUBLIC -fsanitize=address,undefined,float-cast-overflow
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined,float-cast-overflow)
  target_link_options(wavelod_runtime_asan PUBLIC -fsanitize=address,undefined,float-cast-overflow)
endif()
