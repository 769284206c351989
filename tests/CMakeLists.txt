include(doctest)

# Real meshes from Debian packages (installed by scripts/setup). fandisk ships inside CGAL's data
# archive; it is extracted into the build tree once, at configure time.
set(WAVELOD_BUNNY /usr/share/glmark2/models/bunny.obj)
set(WAVELOD_ASSIMP_MODELS /usr/share/assimp/models)
set(WAVELOD_CGAL_DATA /usr/share/doc/libcgal-dev/data.tar.gz)
set(WAVELOD_DATA_DIR ${PROJECT_BINARY_DIR}/data)
set(WAVELOD_FANDISK ${WAVELOD_DATA_DIR}/data/meshes/fandisk.off)
# The camel and the cow: thin parts that a base of 1 % of their triangles does not follow
# (CookOptions::fidelity).
set(WAVELOD_CAMEL ${WAVELOD_DATA_DIR}/data/meshes/camel.off)
set(WAVELOD_COW ${WAVELOD_DATA_DIR}/data/meshes/cow.off)
# The dragon: at the base its growth stops at, the midpoint prediction codes smaller but misses
# the fidelity target that the butterfly meets.
set(WAVELOD_DRAGON ${WAVELOD_DATA_DIR}/data/meshes/ChineseDragon-10kv.off)
if((NOT EXISTS ${WAVELOD_FANDISK} OR NOT EXISTS ${WAVELOD_CAMEL} OR NOT EXISTS ${WAVELOD_COW}
    OR NOT EXISTS ${WAVELOD_DRAGON})
   AND EXISTS ${WAVELOD_CGAL_DATA})
  file(ARCHIVE_EXTRACT INPUT ${WAVELOD_CGAL_DATA} DESTINATION ${WAVELOD_DATA_DIR}
       PATTERNS data/meshes/fandisk.off data/meshes/fandisk_large.off data/meshes/camel.off
                data/meshes/cow.off data/meshes/ChineseDragon-10kv.off)
endif()
foreach(path ${WAVELOD_BUNNY} ${WAVELOD_ASSIMP_MODELS} ${WAVELOD_FANDISK} ${WAVELOD_CAMEL} ${WAVELOD_COW}
            ${WAVELOD_DRAGON})
  if(NOT EXISTS ${path})
    message(WARNING "test data ${path} is missing: run scripts/setup (the tests that need it will fail)")
  endif()
endforeach()

function(wavelod_test_data target)
  target_compile_definitions(${target} PRIVATE WAVELOD_BUNNY_PATH="${WAVELOD_BUNNY}"
                             WAVELOD_FANDISK_PATH="${WAVELOD_FANDISK}"
                             WAVELOD_CAMEL_PATH="${WAVELOD_CAMEL}"
                             WAVELOD_COW_PATH="${WAVELOD_COW}"
                             WAVELOD_DRAGON_PATH="${WAVELOD_DRAGON}"
                             WAVELOD_ASSIMP_MODELS_DIR="${WAVELOD_ASSIMP_MODELS}"
                             WAVELOD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
endfunction()

add_executable(wavelod_tests test_main.cpp fixtures.cpp mesh_io_test.cpp mesh_report_test.cpp bvh_test.cpp
               distance_test.cpp
               decimate_test.cpp range_image_test.cpp reconstruct_test.cpp
               regular_mesh_test.cpp asset_test.cpp lod_test.cpp json_test.cpp patch_gap_test.cpp
               nearest_triangle_test.cpp nearest_triangle_scalar.cpp heap_count.cpp)
target_link_libraries(wavelod_tests PRIVATE wavelod_cooker doctest::doctest meshoptimizer::meshoptimizer wavelod_warnings)
wavelod_test_data(wavelod_tests)
doctest_discover_tests(wavelod_tests)
# The vector and lane-by-lane builds of nearest_triangle.h agree bit for bit only without fused
# multiply-adds, as the cooker compiles them (a compiler contracts them differently otherwise).
set_source_files_properties(nearest_triangle_test.cpp nearest_triangle_scalar.cpp PROPERTIES
                            COMPILE_OPTIONS -ffp-contract=off)

if(WAVELOD_ASAN_TESTS)
  add_executable(wavelod_corpus_asan test_main.cpp fixtures.cpp corpus_test.cpp)
  target_link_libraries(wavelod_corpus_asan PRIVATE wavelod_cooker_asan doctest::doctest wavelod_warnings)
  wavelod_test_data(wavelod_corpus_asan)
  add_test(NAME corpus.asan COMMAND wavelod_corpus_asan)
  set_tests_properties(corpus.asan PROPERTIES TIMEOUT 600
                       ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1")
endif()

# Frame tests on a Vulkan device (lavapipe without a GPU), when the sample renderer is built.
if(TARGET wavelod_renderer)
  add_executable(wavelod_frame_tests test_main.cpp fixtures.cpp frame_test.cpp)
  target_link_libraries(wavelod_frame_tests PRIVATE wavelod_renderer wavelod_cooker doctest::doctest wavelod_warnings)
  wavelod_test_data(wavelod_frame_tests)
  target_compile_definitions(wavelod_frame_tests PRIVATE WAVELOD_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
                             WAVELOD_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  doctest_discover_tests(wavelod_frame_tests PROPERTIES TIMEOUT 300)
  add_test(NAME view COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/view_test.sh $<TARGET_FILE:wavelod-view>
           ${CMAKE_CURRENT_BINARY_DIR}/assets/fandisk.wlod)
  set_tests_properties(view PROPERTIES TIMEOUT 300)
endif()

# The build-step cooking of a game: the asset is cooked by wavelod_cook and read back by the runtime
# (and by the view test). Only with the test data: an ALL target must not break the build without it.
if(EXISTS ${WAVELOD_FANDISK})
  wavelod_cook(TARGET cooked_fandisk INPUT ${WAVELOD_FANDISK} OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/assets/fandisk.wlod
               OPTIONS --base-ratio 0.02 --levels 2)
endif()
add_test(NAME cmake.wavelod_cook COMMAND wavelod info ${CMAKE_CURRENT_BINARY_DIR}/assets/fandisk.wlod --json)
set_tests_properties(cmake.wavelod_cook PROPERTIES PASS_REGULAR_EXPRESSION "\"levels\":2")

add_test(NAME install.consumer COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${PROJECT_BINARY_DIR}
         ${PROJECT_SOURCE_DIR} ${WAVELOD_FANDISK})
set_tests_properties(install.consumer PROPERTIES TIMEOUT 300)

add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:wavelod> ${WAVELOD_BUNNY}
         ${WAVELOD_FANDISK} ${WAVELOD_ASSIMP_MODELS})
set_tests_properties(cli PROPERTIES TIMEOUT 300)
