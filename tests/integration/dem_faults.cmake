# Faults of the other process with real YADE children and the real sphdem-coupler (see the
# header of dem_faults_test.cpp). 34 tests, most start one YADE (2-3 s); about 80 s serial on a
# loaded 2-core machine (CPU time ~25 s), each test 5 s or less.
sphdem_add_gtest(dem_faults_integration_test LABEL integration TIMEOUT 60
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/dem_faults_test.cpp
  LIBS sphdem_transport RUNS_COUPLER)
