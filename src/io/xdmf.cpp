// XDMF 3 light-data file next to an HDF5 snapshot (include/granmix/xdmf.hpp).
#include "granmix/xdmf.hpp"

#include "granmix/atomic_file.hpp"

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "xml_text.hpp"

namespace granmix {
namespace {

// One HDF5 dataset reference as a DataItem.
void hdf_item(std::ostringstream& o, const std::string& indent, const std::string& dims, const char* type,
              int precision, const std::string& file, const char* dataset) {
  o << indent << "<DataItem Dimensions=\"" << dims << "\" NumberType=\"" << type << "\" Precision=\"" << precision
    << "\" Format=\"HDF\">" << file << ":" << dataset << "</DataItem>\n";
}

}  // namespace

std::string xdmf_path_for(const std::string& h5_path) {
  std::filesystem::path p(h5_path);
  p.replace_extension(".xdmf");
  return p.string();
}

std::string xdmf_box_path_for(const std::string& h5_path) {
  std::filesystem::path p(h5_path);
  p.replace_extension();
  return p.string() + "_box.xdmf";
}

namespace {

std::string header() {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
         "<Xdmf Version=\"3.0\" xmlns:xi=\"http://www.w3.org/2001/XInclude\">\n"
         "  <Domain>\n";
}

}  // namespace

std::string xdmf_text(const std::string& h5_file, const Snapshot& s) {
  const std::string f = xml::escape(h5_file);
  const std::string n = std::to_string(s.size());
  const Vec3 L = s.box.lengths();
  std::ostringstream o;
  o << header() << "    <Information Name=\"format\" Value=\"granmix-snapshot 2\"/>\n"
    << "    <Information Name=\"box_lengths\" Value=\"" << xml::num(L.x) << " " << xml::num(L.y) << " " << xml::num(L.z)
    << "\"/>\n"
    << "    <Information Name=\"stage\" Value=\"" << xml::escape(s.stage) << "\"/>\n"
    << "    <Grid Name=\"particles\" GridType=\"Uniform\">\n"
    << "      <Time Value=\"" << xml::num(s.time) << "\"/>\n"
    << "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" NodesPerElement=\"1\">\n";
  // Explicit connectivity 0 ... N-1 (one vertex cell per particle: the id dataset): without it
  // the XDMF 3 library (ParaView's Xdmf3 reader) makes no cells, and only Point Gaussian would
  // show them.
  hdf_item(o, "        ", n, "Int", 8, f, "/particles/trajectory/id");
  o << "      </Topology>\n"
    << "      <Geometry GeometryType=\"XYZ\">\n";
  xml::frame_item(o, "        ", f, "/particles/trajectory/position/value", 0, 1, s.size());
  o << "      </Geometry>\n"
    << "      <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n";
  hdf_item(o, "        ", n, "Float", 8, f, "/particles/trajectory/radius");
  o << "      </Attribute>\n"
    << "      <Attribute Name=\"species\" AttributeType=\"Scalar\" Center=\"Node\">\n";
  hdf_item(o, "        ", n, "Int", 4, f, "/particles/trajectory/species");
  o << "      </Attribute>\n";
  if (!s.velocity.empty()) {
    o << "      <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n";
    xml::frame_item(o, "        ", f, "/particles/trajectory/velocity/value", 0, 1, s.size());
    o << "      </Attribute>\n";
  }
  o << "    </Grid>\n"
    << "  </Domain>\n"
    << "</Xdmf>\n";
  return o.str();
}

std::string xdmf_box_text(const Snapshot& s) {
  const Vec3 L = s.box.lengths();
  std::ostringstream o;
  o << header() << "    <Grid Name=\"box\" GridType=\"Uniform\">\n"
    << "      <Time Value=\"" << xml::num(s.time) << "\"/>\n"
    << "      <Topology TopologyType=\"Hexahedron\" NumberOfElements=\"1\" NodesPerElement=\"8\">\n"
    << "        <DataItem Dimensions=\"1 8\" NumberType=\"Int\" Precision=\"4\" Format=\"XML\">0 1 2 3 4 5 6 7</DataItem>\n"
    << "      </Topology>\n"
    << "      <Geometry GeometryType=\"XYZ\">\n"
    << "        <DataItem Dimensions=\"8 3\" NumberType=\"Float\" Precision=\"8\" Format=\"XML\">\n";
  const double x = L.x, y = L.y, z = L.z;
  const double corners[8][3] = {{0, 0, 0}, {x, 0, 0}, {x, y, 0}, {0, y, 0},
                                {0, 0, z}, {x, 0, z}, {x, y, z}, {0, y, z}};
  for (const auto& c : corners) o << "          " << xml::num(c[0]) << " " << xml::num(c[1]) << " " << xml::num(c[2]) << "\n";
  o << "        </DataItem>\n"
    << "      </Geometry>\n"
    << "    </Grid>\n"
    << "  </Domain>\n"
    << "</Xdmf>\n";
  return o.str();
}

void write_xdmf(const std::string& h5_path, const Snapshot& s) {
  s.validate();
  const std::string h5_name = std::filesystem::path(h5_path).filename().string();
  const std::string particles = xdmf_path_for(h5_path);
  write_file_atomically(particles, xdmf_text(h5_name, s));
  try {
    write_file_atomically(xdmf_box_path_for(h5_path), xdmf_box_text(s));
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(particles, ec);  // both files or neither
    throw;
  }
}

}  // namespace granmix
