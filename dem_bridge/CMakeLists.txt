# The DEM side is a Python package imported by YADE scripts; it knows the wire protocol
# but nothing of the SPH engine. Nothing to compile; installed as share/sphdem/python/sphdem_bridge
# (where an installed sphdem-coupler looks for it) with the example scripts beside it.
install(DIRECTORY sphdem_bridge DESTINATION ${SPHDEM_INSTALL_PYTHONDIR}
        PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY examples/ DESTINATION ${SPHDEM_INSTALL_DATADIR}/examples
        PATTERN "__pycache__" EXCLUDE)
