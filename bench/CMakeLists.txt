# Benchmarks print ratios against a baseline measured in the same run (see docs/benchmarks.md).
find_package(benchmark REQUIRED)

add_executable(distance_bench distance_bench.cpp)
target_link_libraries(distance_bench PRIVATE wavelod_cooker meshoptimizer::meshoptimizer benchmark::benchmark
                      wavelod_warnings)
target_compile_definitions(distance_bench PRIVATE WAVELOD_BUNNY_PATH="/usr/share/glmark2/models/bunny.obj")
