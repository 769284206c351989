# The Vulkan sample renderer (wavelod-view) and the library the frame tests share with it.
# Shaders are compiled to SPIR-V at build time and embedded as arrays (glslangValidator --vn),
# with their #include dependencies tracked through depfiles.
find_package(Vulkan)
find_program(WAVELOD_GLSLANG glslangValidator)
find_path(WAVELOD_STB_DIR stb/stb_image_write.h)
if(NOT Vulkan_FOUND OR NOT WAVELOD_GLSLANG OR NOT WAVELOD_STB_DIR)
  message(WARNING "Vulkan, glslangValidator or stb missing (run scripts/setup): the sample renderer is not built")
  return()
endif()

set(WAVELOD_SHADER_DIR ${PROJECT_SOURCE_DIR}/shaders)
set(generated ${CMAKE_CURRENT_BINARY_DIR}/shaders)
set(shader_headers)
# shader file -> the array it becomes in the generated header <stem>.h
set(shaders mesh.vert kMeshVert mesh.frag kMeshFrag facing.geom kFacingGeom facing.frag kFacingFrag)
list(LENGTH shaders count)
math(EXPR last "${count} - 1")
foreach(i RANGE 0 ${last} 2)
  math(EXPR j "${i} + 1")
  list(GET shaders ${i} shader)
  list(GET shaders ${j} symbol)
  string(REPLACE "." "_" stem ${shader})
  add_custom_command(
    OUTPUT ${generated}/${stem}.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${generated}
    COMMAND ${WAVELOD_GLSLANG} --target-env vulkan1.3 -I${WAVELOD_SHADER_DIR} --vn ${symbol}
            --depfile ${generated}/${stem}.d -o ${generated}/${stem}.h ${WAVELOD_SHADER_DIR}/${shader}
    DEPENDS ${WAVELOD_SHADER_DIR}/${shader}
    DEPFILE ${generated}/${stem}.d
    COMMENT "Compiling shaders/${shader} to SPIR-V"
    VERBATIM)
  list(APPEND shader_headers ${generated}/${stem}.h)
endforeach()

add_library(wavelod_renderer STATIC viewer/vk.cpp viewer/renderer.cpp viewer/scene.cpp ${shader_headers})
target_include_directories(wavelod_renderer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/viewer ${WAVELOD_SHADER_DIR}
                           ${generated} PRIVATE ${WAVELOD_STB_DIR})
target_link_libraries(wavelod_renderer PUBLIC Vulkan::Vulkan wavelod_runtime glm::glm PRIVATE wavelod_warnings)
# stb's implementation is compiled in renderer.cpp; its own warnings are not ours.
set_source_files_properties(viewer/renderer.cpp PROPERTIES COMPILE_OPTIONS "-Wno-missing-field-initializers")

add_executable(wavelod-view viewer/main.cpp)
target_link_libraries(wavelod-view PRIVATE wavelod_renderer wavelod_warnings)
# The interactive window, where GLFW is installed (scripts/setup installs it).
find_package(glfw3 QUIET)
if(glfw3_FOUND)
  target_sources(wavelod-view PRIVATE viewer/window.cpp)
  target_link_libraries(wavelod-view PRIVATE glfw)
  target_compile_definitions(wavelod-view PRIVATE WAVELOD_HAS_WINDOW)
else()
  message(STATUS "GLFW not found: wavelod-view is built without --window")
endif()
