# Tests of the SPH engine's MPI layer (sph_engine/mpi, docs/scaling.md), label `mpi`, each run
# under mpiexec on 1 and 2 ranks. Included from tests/CMakeLists.txt only with SPHDEM_WITH_MPI.
find_package(MPI REQUIRED COMPONENTS CXX)
set(SPHDEM_MPI_TEST_DIR ${CMAKE_CURRENT_LIST_DIR})
# CI runs as root and may have fewer cores than ranks: Open MPI refuses both by default.
execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE _mpiexec_version ERROR_QUIET)
set(SPHDEM_MPIEXEC_FLAGS "")
if(_mpiexec_version MATCHES "Open MPI|OpenRTE")
  set(SPHDEM_MPIEXEC_FLAGS --oversubscribe --allow-run-as-root)
endif()

# sphdem_add_mpi_test(NAME SOURCES ... RANKS 1 2 ...): one executable, one test per rank count
# (NAME_np1, NAME_np2, ...).
function(sphdem_add_mpi_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;RANKS" ${ARGN})
  add_executable(${name} ${T_SOURCES} ${SPHDEM_MPI_TEST_DIR}/mpi_test_main.cpp)
  target_link_libraries(${name} PRIVATE sphdem_sph_mpi GTest::gtest)
  # Shared fixtures (tests/common): case files and their helpers.
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/common/include)
  target_compile_definitions(${name} PRIVATE SPHDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  foreach(np ${T_RANKS})
    add_test(NAME ${name}_np${np}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${SPHDEM_MPIEXEC_FLAGS}
                     ${MPIEXEC_PREFLAGS} $<TARGET_FILE:${name}> ${MPIEXEC_POSTFLAGS})
    # One OpenMP thread per rank: the ranks already fill the cores.
    set_tests_properties(${name}_np${np} PROPERTIES LABELS mpi TIMEOUT ${T_TIMEOUT} PROCESSORS ${np}
                         ENVIRONMENT "OMP_NUM_THREADS=1")
  endforeach()
endfunction()

sphdem_add_mpi_test(test_mpi_decomposition RANKS 1 2
  SOURCES ${SPHDEM_MPI_TEST_DIR}/test_decomposition.cpp)
sphdem_add_mpi_test(test_mpi_migrate RANKS 1 2
  SOURCES ${SPHDEM_MPI_TEST_DIR}/test_migrate.cpp)
sphdem_add_mpi_test(test_mpi_halo RANKS 1 2
  SOURCES ${SPHDEM_MPI_TEST_DIR}/test_halo.cpp)
sphdem_add_mpi_test(test_mpi_reduce RANKS 1 2
  SOURCES ${SPHDEM_MPI_TEST_DIR}/test_reduce.cpp)

# Halo sizes of lattice subdomains against the communication model of docs/scaling.md
# (benchmarks/scaling_model.py --census runs it); not a test.
add_executable(mpi_halo_census ${SPHDEM_MPI_TEST_DIR}/halo_census.cpp)
target_link_libraries(mpi_halo_census PRIVATE sphdem_sph_mpi)

# The solver split over ranks against the serial solver (cavity, Taylor-Green, dam break).
sphdem_add_mpi_test(test_mpi_solver RANKS 1 2 TIMEOUT 600
  SOURCES ${SPHDEM_MPI_TEST_DIR}/test_solver_mpi.cpp)

# Strong and weak scaling of the distributed solver (benchmarks/mpi_scaling.py runs it); not a test.
add_executable(mpi_scaling ${SPHDEM_MPI_TEST_DIR}/mpi_scaling.cpp)
target_link_libraries(mpi_scaling PRIVATE sphdem_sph_mpi)

# The coupler over ranks, DEM side gathered on rank 0 (coupler/mpi): the scheme with an in-process
# fake DEM peer against the serial coupler, and a DEM failure on rank 0 ending every rank.
if(SPHDEM_WITH_COUPLER)
  sphdem_add_mpi_test(test_mpi_coupler RANKS 1 2 TIMEOUT 300
    SOURCES ${SPHDEM_MPI_TEST_DIR}/test_coupler_mpi.cpp)
  target_link_libraries(test_mpi_coupler PRIVATE sphdem_coupling_mpi)
endif()
# The programs with real YADE: sphdem-coupler-mpi on 1 and 2 ranks against sphdem-coupler
# (cavity with 12 free beads to t = 0.1 s), and YADE killed in an interval ending both ranks
# with exit 3 (tests/mpi/coupled_mpi_test.py; about 12 s).
if(SPHDEM_WITH_COUPLER)
  add_test(NAME coupled_mpi_programs_match_serial
    COMMAND /usr/bin/python3 ${SPHDEM_MPI_TEST_DIR}/coupled_mpi_test.py $<TARGET_FILE:sphdem-coupler>
            $<TARGET_FILE:sphdem-coupler-mpi> ${MPIEXEC_EXECUTABLE} ${SPHDEM_MPIEXEC_FLAGS})
  set_tests_properties(coupled_mpi_programs_match_serial PROPERTIES LABELS mpi TIMEOUT 300 PROCESSORS 2)
endif()
# Cost per coupling exchange of gathering the DEM side on rank 0 (docs/scaling.md); not a test.
if(SPHDEM_WITH_COUPLER)
  add_executable(coupler_exchange_bench ${SPHDEM_MPI_TEST_DIR}/coupler_exchange_bench.cpp)
  target_link_libraries(coupler_exchange_bench PRIVATE sphdem_coupling_mpi)
endif()

# The `sph-mpi` program (tests/mpi/sph_mpi_*_test.py, docs/output-format.md "Distributed runs"):
# its joined output against `sph` on 1 and 2 ranks, restarts on another rank count, bad input on
# 2 ranks ending every rank promptly. Each runs mpiexec itself.
string(REPLACE ";" " " _sph_mpi_flags "${SPHDEM_MPIEXEC_FLAGS}")
set(_sph_mpi_args --sph $<TARGET_FILE:sph> --sph-mpi $<TARGET_FILE:sph-mpi>
    "--mpiexec=${MPIEXEC_EXECUTABLE} ${_sph_mpi_flags}")
foreach(np 1 2)
  add_test(NAME sph_mpi_output_np${np}
    COMMAND /usr/bin/python3 ${SPHDEM_MPI_TEST_DIR}/sph_mpi_output_test.py ${_sph_mpi_args} --np ${np}
            --work ${CMAKE_CURRENT_BINARY_DIR}/sph_mpi/output_np${np})
  set_tests_properties(sph_mpi_output_np${np} PROPERTIES LABELS mpi TIMEOUT 120 PROCESSORS ${np})
endforeach()
add_test(NAME sph_mpi_restart_other_ranks
  COMMAND /usr/bin/python3 ${SPHDEM_MPI_TEST_DIR}/sph_mpi_restart_test.py ${_sph_mpi_args}
          --work ${CMAKE_CURRENT_BINARY_DIR}/sph_mpi/restart)
set_tests_properties(sph_mpi_restart_other_ranks PROPERTIES LABELS mpi TIMEOUT 180 PROCESSORS 2)
add_test(NAME sph_mpi_bad_input
  COMMAND /usr/bin/python3 ${SPHDEM_MPI_TEST_DIR}/sph_mpi_bad_input_test.py ${_sph_mpi_args}
          --work ${CMAKE_CURRENT_BINARY_DIR}/sph_mpi/bad_input)
set_tests_properties(sph_mpi_bad_input PROPERTIES LABELS "mpi;bad_input" TIMEOUT 120 PROCESSORS 2)
# ParaView's XDMF reader on a 2-rank run's joined index (tests/mpi/sph_mpi_paraview.py).
sphdem_add_pvpython_test(sph_mpi_opens_in_paraview mpi 180
  ${SPHDEM_MPI_TEST_DIR}/sph_mpi_paraview.py --sph-mpi $<TARGET_FILE:sph-mpi>
  "--mpiexec=${MPIEXEC_EXECUTABLE} ${_sph_mpi_flags}" --work ${CMAKE_CURRENT_BINARY_DIR}/sph_mpi/paraview)
set_tests_properties(sph_mpi_opens_in_paraview PROPERTIES PROCESSORS 2)
