# Benchmarks print ratios against a baseline measured in the same run (see docs/benchmarks.md).
find_package(benchmark REQUIRED)

foreach(name distance_bench decimate_bench reconstruct_bench)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE wavelod_cooker meshoptimizer::meshoptimizer benchmark::benchmark
                        wavelod_warnings)
  target_compile_definitions(${name} PRIVATE WAVELOD_BUNNY_PATH="/usr/share/glmark2/models/bunny.obj"
                             WAVELOD_FANDISK_PATH="${PROJECT_BINARY_DIR}/data/data/meshes/fandisk.off")
endforeach()
