// The XDMF text both writers share (xdmf.cpp for a snapshot, trajectory.cpp for a trajectory):
// escaping, numbers, the file's frame, one particle grid and one box grid (docs/format.md, "XDMF
// files").
#pragma once
#include <cstddef>
#include <cstdio>
#include <ostream>
#include <string>

#include "granmix/number_text.hpp"
#include "granmix/vec3.hpp"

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

/// The XML declaration and the opening of the Xdmf element and its Domain.
inline const char* header() {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
         "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
         "  <Domain>\n";
}

/// Closes what header() opened.
inline const char* footer() { return "  </Domain>\n</Xdmf>\n"; }

/// One uniform grid `name` of the n particles at `time`: Polyvertex topology, the geometry frame
/// `frame` of `frames` of position/value, node attributes radius, species and (when `velocity`)
/// frame `frame` of velocity/value, all in the H5MD file `file` (already escaped).
inline void particle_grid(std::ostream& o, const std::string& indent, const std::string& name, const std::string& file,
                          std::size_t n, double time, std::size_t frame, std::size_t frames, bool velocity) {
  const std::string in = indent + "  ", in2 = indent + "    ";
  auto item = [&](const char* type, int precision, const char* dataset) {
    o << in2 << "<DataItem Dimensions=\"" << n << "\" NumberType=\"" << type << "\" Precision=\"" << precision
      << "\" Format=\"HDF\">" << file << ":" << dataset << "</DataItem>\n";
  };
  o << indent << "<Grid Name=\"" << escape(name) << "\" GridType=\"Uniform\">\n"
    << in << "<Time Value=\"" << exact_text(time) << "\"/>\n"
    << in << "<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">\n";
  // Explicit connectivity 0 ... N-1 (one vertex cell per particle: the id dataset): without it
  // the XDMF 3 library (ParaView's Xdmf3 reader) makes no cells, and only Point Gaussian would
  // show them.
  item("Int", 8, "/particles/trajectory/id");
  o << in << "</Topology>\n" << in << "<Geometry GeometryType=\"XYZ\">\n";
  frame_item(o, in2, file, "/particles/trajectory/position/value", frame, frames, n);
  o << in << "</Geometry>\n" << in << "<Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n";
  item("Float", 8, "/particles/trajectory/radius");
  o << in << "</Attribute>\n" << in << "<Attribute Name=\"species\" AttributeType=\"Scalar\" Center=\"Node\">\n";
  item("Int", 4, "/particles/trajectory/species");
  o << in << "</Attribute>\n";
  if (velocity) {
    o << in << "<Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n";
    frame_item(o, in2, file, "/particles/trajectory/velocity/value", frame, frames, n);
    o << in << "</Attribute>\n";
  }
  o << indent << "</Grid>\n";
}

/// One uniform grid `name`: the box [0, L_x] x [0, L_y] x [0, L_z] at `time` as one hexahedron
/// with inline corner coordinates.
inline void box_grid(std::ostream& o, const std::string& indent, const std::string& name, const Vec3& L, double time) {
  const std::string in = indent + "  ", in2 = indent + "    ";
  const double x = L.x, y = L.y, z = L.z;
  const double c[8][3] = {{0, 0, 0}, {x, 0, 0}, {x, y, 0}, {0, y, 0}, {0, 0, z}, {x, 0, z}, {x, y, z}, {0, y, z}};
  o << indent << "<Grid Name=\"" << escape(name) << "\" GridType=\"Uniform\">\n"
    << in << "<Time Value=\"" << exact_text(time) << "\"/>\n"
    << in << "<Topology TopologyType=\"Hexahedron\" NumberOfElements=\"1\" NodesPerElement=\"8\">\n"
    << in2 << "<DataItem Dimensions=\"1 8\" NumberType=\"Int\" Precision=\"4\" Format=\"XML\">0 1 2 3 4 5 6 7</DataItem>\n"
    << in << "</Topology>\n"
    << in << "<Geometry GeometryType=\"XYZ\">\n"
    << in2 << "<DataItem Dimensions=\"8 3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">";
  for (const auto& p : c) o << " " << exact_text(p[0]) << " " << exact_text(p[1]) << " " << exact_text(p[2]);
  o << "</DataItem>\n" << in << "</Geometry>\n" << indent << "</Grid>\n";
}

}  // namespace granmix::xml
