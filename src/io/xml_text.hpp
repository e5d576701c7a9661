// Text pieces of the XDMF writers (xdmf.cpp for snapshots, trajectory.cpp for trajectories).
#pragma once
#include <cstdio>
#include <string>

namespace granmix::xml {

/// s with the five XML special characters escaped (attribute values and file names).
inline std::string escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

/// A double with every digit it has (%.17g: read back to the same value).
inline std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace granmix::xml
