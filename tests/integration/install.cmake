# The installed `sphdem-coupler` runs the installed cavity with beads and an installed YADE script
# from an empty folder, with the installed DEM bridge (real YADE, ~3 s; fixture in
# tests/unit/install.cmake).
add_test(NAME install_runs_coupled_case
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/unit/check_install.sh coupled ${CMAKE_BINARY_DIR}/test-prefix)
set_tests_properties(install_runs_coupled_case PROPERTIES LABELS integration TIMEOUT 120
                     FIXTURES_REQUIRED sphdem_install)
