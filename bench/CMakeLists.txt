# Benchmarks print ratios against a baseline measured in the same run (see docs/benchmarks.md).
find_package(benchmark REQUIRED)

foreach(name distance_bench decimate_bench reconstruct_bench lod_bench)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE wavelod_cooker meshoptimizer::meshoptimizer benchmark::benchmark
                        wavelod_warnings)
  target_compile_definitions(${name} PRIVATE WAVELOD_BUNNY_PATH="/usr/share/glmark2/models/bunny.obj"
                             WAVELOD_FANDISK_PATH="${PROJECT_BINARY_DIR}/data/data/meshes/fandisk.off")
endforeach()

# Not a Google Benchmark: a table of bytes and PSNR against Draco (draco_encoder, Debian's draco).
add_executable(cook_bench cook_bench.cpp)
target_link_libraries(cook_bench PRIVATE wavelod_cooker wavelod_warnings)
target_compile_definitions(cook_bench PRIVATE WAVELOD_BUNNY_PATH="/usr/share/glmark2/models/bunny.obj")
add_executable(rate_distortion_bench rate_distortion_bench.cpp)
target_link_libraries(rate_distortion_bench PRIVATE wavelod_cooker meshoptimizer::meshoptimizer wavelod_warnings)
target_compile_definitions(rate_distortion_bench PRIVATE WAVELOD_BUNNY_PATH="/usr/share/glmark2/models/bunny.obj"
                           WAVELOD_FANDISK_PATH="${PROJECT_BINARY_DIR}/data/data/meshes/fandisk.off")
