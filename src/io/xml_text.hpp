// Text pieces of the XDMF writers (xdmf.cpp for snapshots, trajectory.cpp for trajectories).
#pragma once
#include <cstddef>
#include <cstdio>
#include <ostream>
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

/// One frame of a (frames, n, 3) float64 dataset as an XDMF DataItem of n x 3 values, at `indent`.
/// One frame: the dataset itself (both of ParaView's XDMF readers read its n * 3 values). Several:
/// frame k selected by XDMF 3's dataspace description after the dataset path,
/// `file:dataset|start:stride:count:dataspace` (ParaView's Xdmf3 readers; an XDMF 2 HyperSlab
/// item was read by these as 0 points, "unrecognized array type").
inline void frame_item(std::ostream& o, const std::string& indent, const std::string& file, const char* dataset,
                       std::size_t frame, std::size_t frames, std::size_t n) {
  o << indent << "<DataItem Dimensions=\"" << n << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << file
    << ":" << dataset;
  if (frames > 1) o << "|" << frame << " 0 0:1 1 1:1 " << n << " 3:" << frames << " " << n << " 3";
  o << "</DataItem>\n";
}

}  // namespace granmix::xml
