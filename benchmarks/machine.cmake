# Machine roofline (Google Benchmark): peak FMA throughput, core clock, and copy/triad bandwidth
# of L2, L3 and memory on 1 and 2 threads. benchmarks/machine.py runs it and writes
# benchmarks/results/machine.csv.
add_executable(bench_machine ${CMAKE_CURRENT_LIST_DIR}/bench_machine.cpp)
# The SPH engine's ISA flags (-march=x86-64-v3 / -v4, see sph_engine/CMakeLists.txt) without
# building the engine: the roofline is that of the instructions the pair loops may use.
target_compile_options(bench_machine PRIVATE $<TARGET_PROPERTY:sphdem_sph,INTERFACE_COMPILE_OPTIONS>
                       # Keep the copy loop a loop: GCC would call memcpy, whose non-temporal
                       # stores on large sizes skip the write-allocate that real code pays.
                       -fno-tree-loop-distribute-patterns)
target_link_libraries(bench_machine PRIVATE benchmark::benchmark OpenMP::OpenMP_CXX)
