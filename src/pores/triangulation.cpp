// Periodic regular triangulation from periodic images (triangulation.hpp). The images of the
// particles within a shell around the box are triangulated by CGAL as an ordinary point set;
// every cell of the periodic triangulation then appears as several translated copies, of which
// the one with canonical translation 0 is kept. A cell is certified when no point outside the
// image set can conflict with its orthosphere; the kept cells must fill the box exactly.
#include "pores/triangulation.hpp"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_cell_base_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_data_structure_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

namespace granmix::pores_detail {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb0 = CGAL::Regular_triangulation_vertex_base_3<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<std::uint32_t, K, Vb0>;  // image id
using Cb0 = CGAL::Regular_triangulation_cell_base_3<K, CGAL::Triangulation_cell_base_3<K>,
                                                     CGAL::Discard_hidden_points>;
using Cb = CGAL::Triangulation_cell_base_with_info_3<std::int32_t, K, Cb0>;  // cell id cache
using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
using RT = CGAL::Regular_triangulation_3<K, Tds>;
using WPoint = K::Weighted_point_3;
using Cell = RT::Cell_handle;

constexpr std::int32_t kUnknown = -2;  // cell id not computed yet
constexpr std::int32_t kMissing = -1;  // canonical copy not among the counted cells

/// One point of the non-periodic triangulation: particle `idx` (into the selection) shifted
/// by `shift` box lengths.
struct Image {
  std::uint32_t idx;
  std::int8_t shift[3];
};

/// (particle, shift) packed so that integer order = lexicographic order (idx, sx, sy, sz).
inline std::uint64_t code(std::uint32_t idx, int sx, int sy, int sz) {
  return (std::uint64_t(idx) << 24) | (std::uint64_t(sx + 128) << 16) |
         (std::uint64_t(sy + 128) << 8) | std::uint64_t(sz + 128);
}

using CellKey = std::array<std::uint64_t, 4>;

/// Canonical form of a simplex of the periodic triangulation: its vertices as (particle,
/// shift) relative to the translation that moves the lexicographically smallest (particle,
/// shift) to shift 0. Two copies of one periodic cell have the same key; the copy with
/// translation 0 is the one counted.
struct Canonical {
  CellKey key;
  int t[3];  ///< translation of this copy (box lengths)
  bool counted() const { return t[0] == 0 && t[1] == 0 && t[2] == 0; }
};

Canonical canonical(const std::vector<Image>& img, const std::uint32_t* ids, int n) {
  Canonical c{};
  std::uint64_t best = ~std::uint64_t(0);
  int bi = 0;
  for (int k = 0; k < n; ++k) {
    const Image& m = img[ids[k]];
    const std::uint64_t v = code(m.idx, m.shift[0], m.shift[1], m.shift[2]);
    if (v < best) best = v, bi = k;
  }
  const Image& m0 = img[ids[bi]];
  for (int d = 0; d < 3; ++d) c.t[d] = m0.shift[d];
  for (int k = 0; k < 4; ++k) c.key[k] = ~std::uint64_t(0);
  for (int k = 0; k < n; ++k) {
    const Image& m = img[ids[k]];
    c.key[k] = code(m.idx, m.shift[0] - c.t[0], m.shift[1] - c.t[1], m.shift[2] - c.t[2]);
  }
  std::sort(c.key.begin(), c.key.begin() + n);
  return c;
}

Canonical canonical_of(const std::vector<Image>& img, Cell c) {
  std::uint32_t ids[4];
  for (int k = 0; k < 4; ++k) ids[k] = c->vertex(k)->info();
  return canonical(img, ids, 4);
}

/// Orthocentre z and squared orthoradius R2 of four weighted points: |z - p_i|^2 - w_i = R2
/// for all i (the power sphere of the cell). Cramer's rule relative to p0; a nearly flat
/// tetrahedron (a sliver of a near-degenerate packing) falls back to CGAL's exact construction,
/// which always succeeds since a cell of a valid triangulation is never exactly flat.
void orthosphere(const std::array<Vec3, 4>& p, const std::array<double, 4>& w, Vec3& z,
                 double& R2) {
  const Vec3 m1 = 2.0 * (p[1] - p[0]), m2 = 2.0 * (p[2] - p[0]), m3 = 2.0 * (p[3] - p[0]);
  const Vec3 a23 = cross(m2, m3), a31 = cross(m3, m1), a12 = cross(m1, m2);
  const double det = dot(m1, a23);
  if (std::fabs(det) > 1e-6 * norm(m1) * norm(m2) * norm(m3)) {
    auto rhs = [&](int i) { return 0.25 * norm2(2.0 * (p[i] - p[0])) - (w[i] - w[0]); };
    const Vec3 zr = (rhs(1) * a23 + rhs(2) * a31 + rhs(3) * a12) / det;
    z = p[0] + zr;
    R2 = norm2(zr) - w[0];
    return;
  }
  using E = CGAL::Exact_predicates_exact_constructions_kernel;
  std::array<E::Weighted_point_3, 4> q;
  for (int k = 0; k < 4; ++k) q[k] = E::Weighted_point_3(E::Point_3(p[k].x, p[k].y, p[k].z), w[k]);
  const E kernel;
  const auto c = kernel.construct_weighted_circumcenter_3_object()(q[0], q[1], q[2], q[3]);
  const auto r2 = kernel.compute_squared_radius_smallest_orthogonal_sphere_3_object()(q[0], q[1], q[2], q[3]);
  z = {CGAL::to_double(c.x()), CGAL::to_double(c.y()), CGAL::to_double(c.z())};
  R2 = CGAL::to_double(r2);
}

/// The weighted points to triangulate (each with its image id) and what they are.
struct ImageSet {
  std::vector<Image> img;
  std::vector<std::pair<WPoint, std::uint32_t>> pts;
};

/// Periodic images whose centre lies in [-shell, L + shell) on every axis, at most kmax[d]
/// box lengths away on axis d.
ImageSet make_images(const std::vector<Vec3>& x, const std::vector<double>& rad, const Vec3& L,
                     double shell, const int kmax[3]) {
  ImageSet s;
  const std::size_t n = x.size();
  s.img.reserve(n * 2);
  s.pts.reserve(n * 2);
  std::vector<std::pair<int, double>> ax[3];
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      ax[d].clear();
      for (int k = -kmax[d]; k <= kmax[d]; ++k) {
        const double v = x[i][d] + k * L[d];  // exact: snapped coordinates (see analyze_pores)
        if (v >= -shell && v < L[d] + shell) ax[d].push_back({k, v});
      }
    }
    const double w = rad[i] * rad[i];
    for (auto [kx, vx] : ax[0])
      for (auto [ky, vy] : ax[1])
        for (auto [kz, vz] : ax[2]) {
          const auto id = std::uint32_t(s.img.size());
          s.img.push_back({std::uint32_t(i), {std::int8_t(kx), std::int8_t(ky), std::int8_t(kz)}});
          s.pts.push_back({WPoint(K::Point_3(vx, vy, vz), w), id});
        }
  }
  return s;
}

/// The counted copies (canonical translation 0) of the triangulation's cells, numbered in
/// CGAL's iteration order (the number is cached in the cell's info, kUnknown elsewhere), and
/// their canonical keys sorted, for looking up the counted copy of any other copy.
struct CountedCells {
  std::vector<Cell> handles;
  std::vector<std::pair<CellKey, std::uint32_t>> keys;
};

CountedCells count_cells(RT& rt, const std::vector<Image>& img) {
  CountedCells cc;
  for (auto c = rt.finite_cells_begin(); c != rt.finite_cells_end(); ++c) {
    const Canonical can = canonical_of(img, c);
    if (!can.counted()) {
      c->info() = kUnknown;
      continue;
    }
    const auto id = std::uint32_t(cc.handles.size());
    c->info() = std::int32_t(id);
    cc.handles.push_back(c);
    cc.keys.push_back({can.key, id});
  }
  return cc;
}

/// Vertices, positions and volumes of the counted cells, each certified: no point outside the
/// image set can conflict with the cell's orthosphere (every such point lies beyond the shell,
/// at distance >= D from the orthocentre). Sets out.why and returns false on the first failure.
bool fill_cells(const CountedCells& cc, const std::vector<Image>& img, double w_max,
                const Vec3& L, double shell, Triangulated& out) {
  out.cells.resize(cc.handles.size());
  for (std::size_t id = 0; id < cc.handles.size(); ++id) {
    const Cell c = cc.handles[id];
    CellData& cd = out.cells[id];
    std::array<double, 4> w;
    for (int k = 0; k < 4; ++k) {
      const auto& wp = c->vertex(k)->point();
      cd.pos[k] = {wp.x(), wp.y(), wp.z()};
      cd.vertex[k] = img[c->vertex(k)->info()].idx;
      w[k] = wp.weight();
    }
    Vec3 z;
    double R2;
    orthosphere(cd.pos, w, z, R2);
    double D = std::numeric_limits<double>::infinity();
    for (int d = 0; d < 3; ++d) D = std::min({D, z[d] + shell, L[d] + shell - z[d]});
    if (!(D > 0 && D * D > (R2 + w_max) * (1 + 1e-9) + 1e-12 * w_max)) {
      out.why = "orthosphere reaches beyond the image shell";
      return false;
    }
    cd.volume = std::fabs(dot(cd.pos[1] - cd.pos[0], cross(cd.pos[2] - cd.pos[0],
                                                            cd.pos[3] - cd.pos[0]))) / 6;
  }
  return true;
}

/// Every periodic cell counted exactly once <=> the counted volume is the box volume. Sets
/// out.why and returns false otherwise.
bool fills_box(const Vec3& L, Triangulated& out) {
  double volume = 0;
  for (const auto& cd : out.cells) volume += cd.volume;
  const double V = L.x * L.y * L.z;
  if (std::fabs(volume - V) > 1e-9 * V) {
    std::ostringstream s;
    s << "counted cells fill " << volume / V << " of the box";
    out.why = s.str();
    return false;
  }
  return true;
}

/// Adjacency of the counted cells: nb[k] is the counted copy of the neighbour opposite vertex
/// k, and nb_mirror[k] identifies the facet on the neighbour's side in a translation-independent
/// way (its opposite vertex's code in the neighbour's canonical frame), needed only to count a
/// facet between a cell and its own periodic image once. Sets out.why and returns false if a
/// neighbour has no counted copy (the certificate should make this impossible).
bool link_neighbours(const RT& rt, const std::vector<Image>& img, const CountedCells& cc,
                     Triangulated& out) {
  // Cell id of any copy, cached in its info.
  auto class_of = [&](Cell c, Canonical* can_out) -> std::int32_t {
    if (rt.is_infinite(c)) return kMissing;
    const Canonical can = canonical_of(img, c);
    if (can_out) *can_out = can;
    if (c->info() >= 0) return c->info();
    auto it = std::lower_bound(cc.keys.begin(), cc.keys.end(), std::make_pair(can.key, std::uint32_t(0)));
    const std::int32_t id = (it != cc.keys.end() && it->first == can.key) ? std::int32_t(it->second) : kMissing;
    c->info() = id;
    return id;
  };
  for (std::size_t id = 0; id < cc.handles.size(); ++id) {
    const Cell c = cc.handles[id];
    CellData& cd = out.cells[id];
    for (int k = 0; k < 4; ++k) {
      const Cell nbh = c->neighbor(k);
      Canonical can;
      const std::int32_t nid = class_of(nbh, &can);
      if (nid < 0) {
        out.why = "neighbour of a counted cell is not counted";
        return false;
      }
      cd.nb[k] = nid;
      cd.nb_mirror[k] = -1;
      if (nid == std::int32_t(id)) {
        // Find which vertex of the canonical copy is opposite the shared facet.
        const Image& m = img[nbh->vertex(nbh->index(c))->info()];
        const std::uint64_t v = code(m.idx, m.shift[0] - can.t[0], m.shift[1] - can.t[1],
                                     m.shift[2] - can.t[2]);
        for (int j = 0; j < 4; ++j) {
          const Image& mj = img[c->vertex(j)->info()];
          if (code(mj.idx, mj.shift[0], mj.shift[1], mj.shift[2]) == v) cd.nb_mirror[k] = std::int8_t(j);
        }
      }
    }
  }
  return true;
}

}  // namespace

Triangulated triangulate(const std::vector<Vec3>& x, const std::vector<double>& rad,
                         const Vec3& L, double shell) {
  Triangulated out;
  int kmax[3];
  for (int d = 0; d < 3; ++d) kmax[d] = int(std::ceil(shell / L[d])) + 1;
  if (std::max({kmax[0], kmax[1], kmax[2]}) > 60) {  // shifts are stored in int8
    out.why = "image shell too thick";
    return out;
  }
  ImageSet images = make_images(x, rad, L, shell, kmax);
  out.points = images.pts.size();
  RT rt(images.pts.begin(), images.pts.end());  // spatially sorted insertion
  images.pts.clear();
  images.pts.shrink_to_fit();
  if (rt.dimension() != 3) {
    out.why = "triangulation is not three-dimensional";
    return out;
  }
  double w_max = 0;
  for (double r : rad) w_max = std::max(w_max, r * r);
  CountedCells cc = count_cells(rt, images.img);
  if (!fill_cells(cc, images.img, w_max, L, shell, out)) return out;
  if (!fills_box(L, out)) return out;
  std::sort(cc.keys.begin(), cc.keys.end());
  if (!link_neighbours(rt, images.img, cc, out)) return out;
  out.ok = true;
  return out;
}

}  // namespace granmix::pores_detail
