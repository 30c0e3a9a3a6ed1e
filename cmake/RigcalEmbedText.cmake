# rigcal_embed_text(target symbol file [FORBIDDEN text]): compiles the bytes of `file` into
# `target` as `const char rigcal::symbol[]` (declare it in a header of the target), regenerated
# whenever the file changes. For texts a program writes out whole, such as the report's scripts:
# the program then needs neither the file nor its package at run time.
function(rigcal_embed_text target symbol file)
  cmake_parse_arguments(ARG "" "FORBIDDEN" "" ${ARGN})
  set(out "${CMAKE_CURRENT_BINARY_DIR}/embedded/${symbol}.cc")
  add_custom_command(OUTPUT "${out}"
    COMMAND ${CMAKE_COMMAND} -DINPUT=${file} -DOUTPUT=${out} -DSYMBOL=${symbol} "-DFORBIDDEN=${ARG_FORBIDDEN}"
      -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    DEPENDS "${file}" ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    COMMENT "Embedding ${file} as ${symbol}"
    VERBATIM)
  target_sources(${target} PRIVATE "${out}")
endfunction()
