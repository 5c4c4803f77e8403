#pragma once
#include <vector>

#include "core/metrics/particle_set.hpp"

namespace ff::metrics {

// Eq. 14 helpers: closed forms and the exact sphere-box intersection volume.

// Volume of the cap of height h (0 <= h <= 2R) cut from a sphere of radius R.
double sphere_cap_volume(double radius, double height);
// Volume of the lens shared by two spheres whose centres are d apart (0 if they do not overlap;
// the smaller sphere if one holds the other).
double lens_volume(double ra, double rb, double d);
// Area of the disc (centre cx, cy; radius rho) inside the rectangle [x0, x1] x [y0, y1], in
// closed form (infinite bounds allowed).
double disc_rectangle_area(double cx, double cy, double rho, double x0, double x1, double y0, double y1);
// Volume of the sphere inside the box [lo, hi]: the disc-rectangle area integrated over z,
// piecewise between the heights where the section meets an edge or a corner, by adaptive
// Simpson quadrature (each piece to 1e-11 of itself); closed forms where only z faces cut it.
double sphere_box_volume(const Vec3& center, double radius, const Vec3& lo, const Vec3& hi);

// Solid volume fraction psi (Eq. 14): particle volume inside the box (the parts outside cut off
// exactly, periodic images included), minus the overlap lens of every overlapping pair whose lens
// centre (the centre of its intersection circle) lies inside the box, over the box volume.
struct VolumeFraction {
  double psi = 0.0;
  double solid_volume = 0.0;    // particle volume inside the box, m^3
  double overlap_volume = 0.0;  // lens volume subtracted, m^3
  double box_volume = 0.0;
};
VolumeFraction volume_fraction(const Particles& p, const PeriodicBox& box, const std::vector<ClosePair>& pairs,
                               const Region& region);

}  // namespace ff::metrics
