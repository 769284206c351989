# The cooker: mesh I/O, analysis and measurement now; range images, decimation, remeshing, wavelet
# analysis and the asset writer as they land. A static library that the CLI, tests and benchmarks
# share, so each is compiled once.
set(WAVELOD_COOKER_SOURCES
    mesh.cpp
    mesh_report.cpp
    bvh.cpp
    distance.cpp
    decimate.cpp
    cover_merge.cpp
    patch_gap.cpp
    range_image.cpp
    reconstruct.cpp
    regular_mesh.cpp
    cook.cpp
    io/file.cpp
    io/mesh_io.cpp
    io/obj.cpp
    io/off.cpp
    io/ply.cpp
    io/gltf.cpp)

# The cooker links the runtime (closed-loop coding: one copy of the reconstruction code).
function(wavelod_cooker_library name runtime)
  add_library(${name} STATIC ${WAVELOD_COOKER_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -ffp-contract=off) # as the runtime: bit-exact reconstruction
  target_link_libraries(${name} PUBLIC glm::glm ${runtime} wavelod_runtime_internal
                        PRIVATE meshoptimizer::meshoptimizer TinyGLTF::TinyGLTF Threads::Threads wavelod_warnings)
endfunction()

wavelod_cooker_library(wavelod_cooker wavelod_runtime)

add_executable(wavelod cli/main.cpp cli/args.cpp cli/info.cpp cli/convert.cpp cli/compare.cpp cli/base.cpp cli/scan.cpp cli/mesh_from_scans.cpp cli/remesh.cpp cli/cook.cpp)
target_compile_definitions(wavelod PRIVATE WAVELOD_VERSION="${PROJECT_VERSION}")
target_link_libraries(wavelod PRIVATE wavelod_cooker wavelod_warnings)

if(WAVELOD_ASAN_TESTS)
  # The same sources under AddressSanitizer and UBSan, for the hostile-input corpus test. GCC's
  # "undefined" leaves out float-cast-overflow (a float out of an integer's range converted to
  # it), which hostile numbers in a file reach: asked for by name.
  wavelod_cooker_library(wavelod_cooker_asan wavelod_runtime_asan)
  target_compile_options(wavelod_cooker_asan PUBLIC -fsanitize=address,undefined,float-cast-overflow
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined,float-cast-overflow)
  target_link_options(wavelod_cooker_asan PUBLIC -fsanitize=address,undefined,float-cast-overflow)
endif()
