// A loop over [0, n) on `threads` threads, each over one contiguous part, or plainly on one:
// with one thread the loop is not outlined into an OpenMP region (which costs the compiler its
// view of the loop, and the serial engine its speed). body(begin, end) does the work.
#pragma once
#include <omp.h>

#include <algorithm>
#include <cstddef>

namespace granmix {

template <class Body>
void parallel_for(std::size_t n, int threads, Body&& body) {
  if (threads <= 1 || n < 2) {
    body(std::size_t(0), n);
    return;
  }
#pragma omp parallel num_threads(threads)
  {
    const std::size_t nt = std::size_t(omp_get_num_threads()), t = std::size_t(omp_get_thread_num());
    body(n * t / nt, n * (t + 1) / nt);
  }
}

/// The same, for a body that returns a value: the maximum over the parts (exact, so the same for
/// any number of threads).
template <class Body>
double parallel_max(std::size_t n, int threads, Body&& body) {
  if (threads <= 1 || n < 2) return body(std::size_t(0), n);
  double best = 0.0;
#pragma omp parallel num_threads(threads) reduction(max : best)
  {
    const std::size_t nt = std::size_t(omp_get_num_threads()), t = std::size_t(omp_get_thread_num());
    best = std::max(best, body(n * t / nt, n * (t + 1) / nt));
  }
  return best;
}

}  // namespace granmix
