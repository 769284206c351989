# wavelod_cook(TARGET name INPUT mesh OUTPUT asset.wlod [OPTIONS cook options...])
#
# Cooks a mesh into a .wlod asset as a build step: a custom command that reruns when the input or
# the cooker changes, and a target `name` (built by default) that a game's targets can depend on.
#   wavelod_cook(TARGET bunny_lod INPUT ${CMAKE_SOURCE_DIR}/art/bunny.glb
#                OUTPUT ${CMAKE_BINARY_DIR}/assets/bunny.wlod OPTIONS --precision 0.0001)
# The cooker is the `wavelod` target of this build, or WAVELOD_COOK_EXECUTABLE when set.
function(wavelod_cook)
  cmake_parse_arguments(ARG "" "TARGET;INPUT;OUTPUT" "OPTIONS" ${ARGN})
  if(NOT ARG_TARGET OR NOT ARG_INPUT OR NOT ARG_OUTPUT)
    message(FATAL_ERROR "wavelod_cook: TARGET, INPUT and OUTPUT are required")
  endif()
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "wavelod_cook: unknown arguments ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  if(WAVELOD_COOK_EXECUTABLE)
    set(cooker ${WAVELOD_COOK_EXECUTABLE})
  elseif(TARGET wavelod)
    set(cooker $<TARGET_FILE:wavelod>)
  else()
    message(FATAL_ERROR "wavelod_cook: no cooker (build the wavelod target or set WAVELOD_COOK_EXECUTABLE)")
  endif()
  get_filename_component(input ${ARG_INPUT} ABSOLUTE)
  get_filename_component(output ${ARG_OUTPUT} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_BINARY_DIR})
  get_filename_component(output_dir ${output} DIRECTORY)
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${output_dir}
    COMMAND ${cooker} cook ${input} -o ${output} ${ARG_OPTIONS}
    DEPENDS ${input} $<$<TARGET_EXISTS:wavelod>:wavelod>
    COMMENT "Cooking ${ARG_INPUT} -> ${ARG_OUTPUT}"
    VERBATIM)
  add_custom_target(${ARG_TARGET} ALL DEPENDS ${output})
endfunction()
