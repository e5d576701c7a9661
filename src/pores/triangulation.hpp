// Periodic regular triangulation of a sphere packing, built from periodic images in a shell
// around the box and certified exact (docs/pores.md, "Periodic boxes"). Private to src/pores;
// CGAL is confined to triangulation.cpp.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "granmix/pores.hpp"
#include "granmix/vec3.hpp"

namespace granmix::pores_detail {

/// One cell (tetrahedron) of the periodic triangulation, as its counted copy.
struct CellData {
  std::array<std::uint32_t, 4> vertex;  ///< indices into the selection
  std::array<Vec3, 4> pos;              ///< image coordinates of this (counted) copy
  std::array<std::int32_t, 4> nb;       ///< cell id of the neighbour opposite vertex k
  /// For a neighbour that is this cell's own periodic image: the index, in this cell's vertex
  /// order, of the neighbour's vertex opposite the shared facet (-1 otherwise). Lets such a
  /// facet be counted once, from the side with the smaller opposite-vertex index.
  std::array<std::int8_t, 4> nb_mirror;
  TangentSphere sphere;   ///< pore sphere, filled in by analyze_pores
  double volume = 0;      ///< m^3
  double void_volume = 0; ///< m^3, filled in by analyze_pores
};

struct Triangulated {
  std::vector<CellData> cells;  ///< one per periodic cell, ids = positions
  std::size_t points = 0;       ///< particles + images triangulated
  bool ok = false;              ///< certified: the cells are exactly the periodic triangulation
  std::string why;              ///< reason the certificate failed
};

/// Regular triangulation (weights r^2) of the wrapped centres x (radii rad) in the periodic box
/// of lengths L, from every image whose centre lies within `shell` of the box. The coordinates
/// and L must be multiples of a common power of two so that images are exact translates.
/// ok = false (with why) if the shell is too thin to certify every cell; the caller widens it.
Triangulated triangulate(const std::vector<Vec3>& x, const std::vector<double>& rad,
                         const Vec3& L, double shell);

}  // namespace granmix::pores_detail
