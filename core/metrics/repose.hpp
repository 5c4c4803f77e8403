#pragma once
#include <vector>

#include "core/world/particles.hpp"

namespace ff::metrics {

// Angle of repose of a heap centred at `axis` (x, y) on the bed z = bed_z (docs/study.md Case 2).
// Profile: in radial bins [k w, (k+1) w) of the centre's distance to the axis, the top of the
// highest sphere (z + R - bed_z); the heap's profile runs out from the first occupied bin to the
// last bin before an empty one (its foot: particles beyond rolled away alone). H = the highest
// top of the profile. Fit: least-squares line through (bin centre, top) over the profile bins
// whose top lies in [fit_low H, fit_high H]; angle = atan(-slope). Base: R_base = the outer edge
// (r_i + R_i) of the farthest particle of the profile bins, D_base = 2 R_base;
// angle_2h_d = atan(2 H / D_base).
struct ReposeAngle {
  double angle_fit = 0.0;  // rad, NaN with fewer than 2 bins in the fit band
  double angle_2h_d = 0.0;  // rad
  double height = 0.0, base_diameter = 0.0;  // m
  int fit_bins = 0;
  std::vector<double> bin_centre, bin_top;  // the profile (empty bins: no entry)
};
ReposeAngle repose_angle(const Particles& p, const Vec3& axis, double bed_z, double bin_width, double fit_low,
                         double fit_high);

// Clumping beside the angle: the fraction of the particles whose centre still lies within
// `radius` of the axis (x, y) after the lift, the footprint the powder was filled in. A powder
// that flows spreads beyond it; one that clumps stays standing as the cylinder's plug (1).
double retained_fraction(const Particles& p, const Vec3& axis, double radius);

}  // namespace ff::metrics
