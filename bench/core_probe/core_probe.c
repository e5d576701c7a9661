/* Do the machine's CPUs share a core? One process of compute-bound work (FMA throughput: 8
   independent chains of 4-wide FMAs, no memory traffic) timed alone and as two processes at
   once. On two physical cores each copy runs as fast as alone; on two hardware threads of one
   core (SMT siblings, as many cloud "2 vCPU" instances are) each runs at about half speed.
   Usage: core_probe SECONDS_OF_WORK_SCALE   (prints the wall seconds of its work) */
#include <immintrin.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char** argv) {
  long n = (argc > 1 ? atol(argv[1]) : 1) * 100000000L;
  __m256d a[8], m = _mm256_set1_pd(0.999999), c = _mm256_set1_pd(1e-7);
  for (int k = 0; k < 8; ++k) a[k] = _mm256_set1_pd(1.0 + k);
  double t0 = now();
  for (long i = 0; i < n; ++i)
    for (int k = 0; k < 8; ++k) a[k] = _mm256_fmadd_pd(a[k], m, c);
  double t = now() - t0;
  double s = 0;
  for (int k = 0; k < 8; ++k) s += a[k][0];
  printf("%.4f %g\n", t, s);
  return 0;
}
