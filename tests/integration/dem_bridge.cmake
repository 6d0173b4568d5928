# DEM bridge against real YADE (Debian's python3-yade). Each test starts one YADE child (~3 s).
sphdem_add_gtest(dem_bridge_integration_test LABEL integration TIMEOUT 60
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/dem_bridge_test.cpp
  LIBS sphdem_transport sphdem_coupling_physics)
