# The programs rigcal installs, each with its man page (Debian policy: every program in /usr/bin
# has one; lintian's no-manual-page).
#
# A page is generated at build time by help2man from the program's own --help and --version, so
# that its options are never out of date, and from the hand-written docs/man/<program>.h2m: the
# NAME line, the DESCRIPTION before the option list, EXIT STATUS, FILES, EXAMPLES and SEE ALSO
# (help2man's include format; lines before the first [section] that start with "-" are more
# help2man options, e.g. --help-option). It is installed compressed as policy wants (gzip -9n: no
# name or time stamp in the file) into man1.

find_program(RIGCAL_HELP2MAN help2man)
if(NOT RIGCAL_HELP2MAN)
  message(FATAL_ERROR "help2man not found: install the Debian package 'help2man' (or run scripts/install-deps)")
endif()
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/man)

# rigcal_install_programs(PROGRAM...): installs each program target into bin and its man page
# into man1; a program without docs/man/PROGRAM.h2m stops the configuration.
function(rigcal_install_programs)
  foreach(program IN LISTS ARGN)
    set(include ${PROJECT_SOURCE_DIR}/docs/man/${program}.h2m)
    if(NOT EXISTS ${include})
      message(FATAL_ERROR "${program} is installed without a man page: write ${include} (cmake/RigcalManPages.cmake)")
    endif()
    set(page ${PROJECT_BINARY_DIR}/man/${program}.1)
    # help2man runs the program under its own name (the page's title) through man_page_help.awk.
    set(help ${PROJECT_BINARY_DIR}/man/bin/${program})
    file(GENERATE OUTPUT ${help}
      CONTENT "#!/bin/bash\nset -o pipefail\n'$<TARGET_FILE:${program}>' \"$@\" | awk -f '${PROJECT_SOURCE_DIR}/cmake/man_page_help.awk'\n"
      FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
    add_custom_command(OUTPUT ${page}.gz
      COMMAND ${RIGCAL_HELP2MAN} --no-info --section=1 --include=${include} --output=${page} ${help}
      COMMAND gzip -9nf ${page}
      DEPENDS ${program} ${include} ${help} ${PROJECT_SOURCE_DIR}/cmake/man_page_help.awk
      COMMENT "Generating the man page of ${program} (help2man)"
      VERBATIM)
    add_custom_target(${program}_man_page ALL DEPENDS ${page}.gz)
    install(TARGETS ${program} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    install(FILES ${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  endforeach()
endfunction()
