# Run at every build (target polydem_version): writes generated/polydem/version.hpp with
# the current `git describe`, and only when it changed (configure_file keeps the file
# otherwise), so that the version recorded in every output is the one actually built,
# not the one of the last CMake configure.
# Inputs: -DSRC=<source dir> -DOUT=<version.hpp> -DPROJECT_VERSION=<x.y.z>
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${SRC}
  OUTPUT_VARIABLE POLYDEM_GIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT POLYDEM_GIT)
  set(POLYDEM_GIT "nogit")
endif()
configure_file(${SRC}/cmake/version.hpp.in ${OUT} @ONLY)
