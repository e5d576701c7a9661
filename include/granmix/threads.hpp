// Threads inside a run (OpenMP). Every threaded part of the engine gives results that do not
// depend on the thread count, to the last bit (docs/performance.md, "Threads"): the force loop
// reproduces the serial order of every particle's force sum, and reductions are maxima or
// stay serial. Code: src/contact/threads.cpp.
#pragma once

namespace granmix {

/// Threads the engine uses: the last set_thread_count(), else OMP_NUM_THREADS, else the
/// number of cores (OpenMP's default).
int thread_count();
/// Sets the threads of every later parallel part; n >= 1 (throws std::invalid_argument).
void set_thread_count(int n);
/// The cores OpenMP sees (omp_get_num_procs).
int core_count();

}  // namespace granmix
