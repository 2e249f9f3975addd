# The man page and the bash completion of the grainpress command, made at
# build time from the command's own definition, so neither can drift from
# the options (campaign/cli/conventions.hpp):
#   grainpress.1          help2man on `grainpress --help-all` (every
#                         subcommand's help, defaults included)
#   grainpress.bash       `grainpress --completion bash`
# Both are written to the build directory of campaign/ and installed to
# share/man/man1 and share/bash-completion/completions/grainpress.
# help2man is a build dependency (Debian package help2man, tools/install-deps).
# Included from campaign/CMakeLists.txt after the grainpress target.
include(GNUInstallDirs)
find_program(GP_HELP2MAN help2man REQUIRED)

set(GP_MANPAGE ${CMAKE_CURRENT_BINARY_DIR}/grainpress.1)
set(GP_COMPLETION ${CMAKE_CURRENT_BINARY_DIR}/grainpress.bash)
add_custom_command(
  OUTPUT ${GP_MANPAGE}
  COMMAND ${GP_HELP2MAN} --no-info --no-discard-stderr --help-option=--help-all
          --version-string=${PROJECT_VERSION}
          --name=compaction\ of\ elastic-plastic\ granular\ matter\ with\ a\ bonded\ particle\ model
          --output=${GP_MANPAGE} $<TARGET_FILE:grainpress>
  DEPENDS grainpress
  COMMENT "Generating the man page grainpress.1 (help2man)"
  VERBATIM)
add_custom_command(
  OUTPUT ${GP_COMPLETION}
  COMMAND $<TARGET_FILE:grainpress> --completion bash > ${GP_COMPLETION}
  DEPENDS grainpress
  COMMENT "Generating the bash completion grainpress.bash"
  VERBATIM)
add_custom_target(grainpress_docs ALL DEPENDS ${GP_MANPAGE} ${GP_COMPLETION})

install(FILES ${GP_MANPAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${GP_COMPLETION} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME grainpress)
