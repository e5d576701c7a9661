// Numbers as text. In messages: printf's %g (six significant digits, exponent when small or large), so
// that a tolerance of 1e-6 reads "1e-06", not std::to_string's "0.000001" (or "0.000000" for 1e-7);
// in files, exact_text.
#pragma once
#include <cstdio>
#include <string>

namespace granmix {

/// `x` as printf("%g") writes it: "1e-06", "0.72", "5e+08", "nan", "inf".
inline std::string gtext(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

/// `x` with every digit it has (%.17g): text that reads back as the same double (files other
/// programs read: XDMF, LAMMPS decks, CSV of the commands).
inline std::string exact_text(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

}  // namespace granmix
