#pragma once
// Target fixtures of the reference experiments: which part of the fabric is modelled, and which
// particles the clamps hold still ("clamped means the fabric particles in the clamp do not move").
//
//   strip_two_fixed_two_free    a strip `width` wide (long edges free along x), held along two
//                               straight edges `span` apart (the FSP strip, 5.08 x 10.16 cm)
//   strip_two_clamped_two_free  the same with the aluminium cylinder strip's defaults
//                               (10.16 wide, 20.32 between straight clamp lines)
//   clamped_circle              a panel clamped outside a circular aperture of `diameter`; only
//                               the circle plus the clamp band is modelled
//   strip_across_circle         a strip `width` wide laid across a circular aperture of
//                               `diameter`, clamped outside the circle, long edges free
// Each models the clamp as a band `clamp` wide beyond the free region.
#include <string>

namespace weft {

struct Fixture {
  std::string kind = "strip_two_fixed_two_free";
  double width = 5.08;     // cm, strip width along y (long edges free)
  double span = 10.16;     // cm, free span along x between the fixed edges (straight strips)
  double diameter = 10.16; // cm, aperture (clamped_circle, strip_across_circle)
  double clamp = 0.1;      // cm, width of the modelled clamped band
  bool clamp_slips = false;  // the band held by friction (free particles, gripped by the solver), not fixed

  bool circular() const { return kind == "clamped_circle" || kind == "strip_across_circle"; }
  // Whether the lattice covers the bounding rectangle along x (y) and is trimmed to the modelled
  // fabric, rather than holding whole yarns within it: the circle's extent along x (and y for
  // clamped_circle). A strip's width always holds whole yarns, so its free edges are yarn edges.
  bool trims_x() const { return circular(); }
  bool trims_y() const { return kind == "clamped_circle"; }
  // Half extents of the rectangle that bounds the modelled fabric, centred on the origin.
  double half_x() const;
  double half_y() const;
  // Whether fabric at (x, y) is modelled at all (circular fixtures model only the aperture plus
  // the clamp band; straight strips the whole rectangle).
  bool modelled(double x, double y) const;
  // Whether a fabric particle at (x, y) is held by the clamp.
  bool clamped(double x, double y) const;
  // Areas of the modelled and of the clamped fabric within the rectangle |x| <= lx, |y| <= ly
  // (the generated lattice's footprint; default: all of it), cm^2.
  double modelled_area(double lx = 1e30, double ly = 1e30) const;
  double clamped_area(double lx = 1e30, double ly = 1e30) const;
};

}  // namespace weft
