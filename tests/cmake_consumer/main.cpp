// Uses the installed libraries: reads a LAMMPS data file, evaluates the forces of a System and
// analyses the packing (and its pores when granmix was built with CGAL). Exit 0 only when the
// packing is what W1 is: 1050 spheres, a contact network, coordination above 4.
#include <cstdio>

#include "granmix/analysis.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/system.hpp"
#ifdef GRANMIX_HAVE_PORES
#include "granmix/pores.hpp"
#endif

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: consumer DATA\n");
    return 2;
  }
  const granmix::Snapshot s = granmix::read_lammps_data(argv[1]);
  granmix::System sys(s);
  sys.request_stats();
  sys.compute_forces();
  const granmix::StaticAnalysis a = granmix::analyze_static(s);
  std::printf("%zu particles, %zu contacts, C* = %.4f\n", sys.particles.size(), sys.stats().contacts, a.C_star);
  bool ok = s.size() == 1050 && sys.stats().contacts == a.contacts && a.C_star > 4;
#ifdef GRANMIX_HAVE_PORES
  const granmix::PoreNetwork net = granmix::analyze_pores(s);
  std::printf("%zu pore bodies\n", net.bodies.size());
  ok = ok && !net.bodies.empty();
#endif
  return ok ? 0 : 1;
}
