# The `sphdem-coupler` program: coupled SPH (native engine) + DEM (YADE child process) runs.
add_executable(sphdem-coupler coupler_main.cpp)
target_link_libraries(sphdem-coupler PRIVATE sphdem_coupling CLI11::CLI11)
install(TARGETS sphdem-coupler RUNTIME DESTINATION ${SPHDEM_INSTALL_BINDIR})
