#include "granmix/threads.hpp"

#include <omp.h>

#include <stdexcept>
#include <string>

namespace granmix {

int thread_count() { return omp_get_max_threads(); }

void set_thread_count(int n) {
  if (n < 1) throw std::invalid_argument("thread count must be >= 1 (got " + std::to_string(n) + ")");
  omp_set_num_threads(n);
}

int core_count() { return omp_get_num_procs(); }

}  // namespace granmix
