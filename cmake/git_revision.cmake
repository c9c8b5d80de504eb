# Writes the version header (cmake/version.hpp.in) with the current git revision; run by the
# roverlab_version target at every build (CMakeLists.txt), not only at configure time:
#   cmake -DSOURCE_DIR=<checkout> -DTEMPLATE=<version.hpp.in> -DOUTPUT=<header>
#         -DPROJECT_VERSION=<x.y.z> -P git_revision.cmake
# configure_file leaves the header untouched (content and time stamp) when the revision is
# the same, so a build without a new commit recompiles nothing; after a commit only the files
# that include roverlab/version.hpp recompile. Outside a git checkout the revision is "unknown".
#
# Manual check (a new commit changes `roverlab --version` without re-running cmake):
#   build/app/roverlab --version; git commit --allow-empty -m test; cmake --build build
#   --target roverlab; build/app/roverlab --version    # shows the new short revision
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE ROVERLAB_GIT_REVISION
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE git_rc)
if(NOT git_rc EQUAL 0 OR ROVERLAB_GIT_REVISION STREQUAL "")
  set(ROVERLAB_GIT_REVISION "unknown")
endif()
configure_file(${TEMPLATE} ${OUTPUT} @ONLY)
