#pragma once
// Plain-weave generator (model.md "Woven geometry"): a rectangle of N layers, each yarn two
// particle chains 2 l3 apart, heights +l2, +l2, 0, -l2, -l2, 0 along a chain (period 12 l1),
// warp chains along x and fill chains along y, phased so that where a warp yarn is up the fill
// yarn under it is down. Bars join consecutive particles of a chain and, optionally, the
// side-by-side particles of the two chains of a yarn. Circular fixtures get a lattice that covers
// their bounding square, trimmed to the fabric they model (Fixture::modelled); the chains are
// then shorter and a bar joins only particles that are both modelled.
#include "geometry/fixture.hpp"
#include "geometry/woven_geometry.hpp"
#include "state/bond_table.hpp"
#include "materials/material.hpp"
#include "state/particle_state.hpp"

namespace weft {

struct WeaveStats {
  std::size_t particles = 0, bars = 0, fixed = 0;
  std::size_t per_layer = 0;       // particles in each layer (every layer is the same lattice)
  int warp_yarns = 0, fill_yarns = 0;
  double lattice_hx = 0, lattice_hy = 0;  // half extents of the lattice's footprint (each particle
                                          // stands for a 2 l1 x 2 l1 cell), before trimming
  double top_z = 0, bottom_z = 0;  // outer surfaces of the stack
};

// Height of particle n of a chain in the period-6 sequence, in units of l2.
int weave_height(int n);

WeaveStats generate_weave(const WovenGeometry& g, const Fixture& fixture, int layers, bool pair_bars,
                          const Material& yarn, int material_index, ParticleState& p, BondTable& bonds);

}  // namespace weft
