// psi = (sum V_i + sum (V_j - V_j,cap) - V_overlap) / (lb wb hb)   (Eq. 14)
#include "core/metrics/volume.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/model/sphere.hpp"

namespace ff::metrics {

namespace {
constexpr double kPi = std::numbers::pi;

// Antiderivative of sqrt(rho^2 - x^2).
double half_chord_integral(double x, double rho) {
  const double u = std::clamp(x / rho, -1.0, 1.0);
  const double x_c = u * rho;
  return 0.5 * (x_c * std::sqrt(std::max(0.0, rho * rho - x_c * x_c)) + rho * rho * std::asin(u));
}

// Volume of a sphere between heights t0 < t1 measured from its centre (|t| <= R).
double slab_volume(double radius, double t0, double t1) {
  auto f = [&](double t) { return radius * radius * t - t * t * t / 3.0; };
  return kPi * (f(t1) - f(t0));
}

template <class F>
double simpson_adaptive(const F& f, double a, double b, double fa, double fm, double fb, double whole,
                        double tolerance, int depth) {
  const double m = 0.5 * (a + b);
  const double lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = f(lm), frm = f(rm);
  const double left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
  const double right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
  const double delta = left + right - whole;
  if (depth <= 0 || std::abs(delta) <= 15.0 * tolerance) return left + right + delta / 15.0;
  return simpson_adaptive(f, a, m, fa, flm, fm, left, 0.5 * tolerance, depth - 1) +
         simpson_adaptive(f, m, b, fm, frm, fb, right, 0.5 * tolerance, depth - 1);
}
}  // namespace

double sphere_cap_volume(double radius, double height) {
  return kPi * height * height * (3.0 * radius - height) / 3.0;
}

double lens_volume(double ra, double rb, double d) {
  if (d >= ra + rb) return 0.0;
  const double r_small = std::min(ra, rb);
  if (d <= std::abs(ra - rb)) return model::sphere_volume(r_small);
  const double s = ra + rb - d;
  return kPi * s * s * (d * d + 2.0 * d * (ra + rb) - 3.0 * (ra - rb) * (ra - rb)) / (12.0 * d);
}

double disc_rectangle_area(double cx, double cy, double rho, double x0, double x1, double y0, double y1) {
  if (!(rho > 0.0)) return 0.0;
  x0 -= cx; x1 -= cx; y0 -= cy; y1 -= cy;
  const double a = std::max(x0, -rho), b = std::min(x1, rho);
  if (!(a < b) || !(y0 < y1)) return 0.0;
  // Between these abscissae the chord's upper end is either the circle or y1, the lower end the
  // circle or y0, and their difference keeps its sign: each piece integrates in closed form.
  std::array<double, 6> cut{a, b, a, a, a, a};
  int n = 2;
  for (double y : {y0, y1})
    if (std::abs(y) < rho) {
      const double x = std::sqrt(rho * rho - y * y);
      for (double c : {-x, x})
        if (c > a && c < b) cut[n++] = c;
    }
  for (int i = 1; i < n; ++i)  // insertion sort of at most 6
    for (int j = i; j > 0 && cut[j] < cut[j - 1]; --j) std::swap(cut[j], cut[j - 1]);
  double area = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    const double p = cut[k], q = cut[k + 1];
    if (!(q > p)) continue;
    const double m = 0.5 * (p + q);
    const double s = std::sqrt(std::max(0.0, rho * rho - m * m));
    const bool upper_circle = s < y1, lower_circle = -s > y0;
    const double upper = upper_circle ? s : y1, lower = lower_circle ? -s : y0;
    if (upper <= lower) continue;
    const double chord = half_chord_integral(q, rho) - half_chord_integral(p, rho);
    area += (upper_circle ? chord : y1 * (q - p)) - (lower_circle ? -chord : y0 * (q - p));
  }
  return area;
}

double sphere_box_volume(const Vec3& c, double radius, const Vec3& lo, const Vec3& hi) {
  const double t0 = std::max(lo.z() - c.z(), -radius), t1 = std::min(hi.z() - c.z(), radius);
  if (!(t0 < t1)) return 0.0;
  const bool inside_x = c.x() - radius >= lo.x() && c.x() + radius <= hi.x();
  const bool inside_y = c.y() - radius >= lo.y() && c.y() + radius <= hi.y();
  if (inside_x && inside_y) return slab_volume(radius, t0, t1);
  // nearest point of the rectangle farther than R: nothing inside
  const double dx = std::max({lo.x() - c.x(), 0.0, c.x() - hi.x()});
  const double dy = std::max({lo.y() - c.y(), 0.0, c.y() - hi.y()});
  if (dx * dx + dy * dy >= radius * radius) return 0.0;

  // Heights (from the centre) where the section's radius equals the distance to an edge line
  // or a corner: the area's formula changes there, so the quadrature pieces end there.
  std::vector<double> cuts{t0, t1};
  std::vector<double> distances;
  for (double ex : {c.x() - lo.x(), hi.x() - c.x()}) {
    if (std::isfinite(ex)) distances.push_back(std::abs(ex));
    for (double ey : {c.y() - lo.y(), hi.y() - c.y()})
      if (std::isfinite(ex) && std::isfinite(ey)) distances.push_back(std::hypot(ex, ey));
  }
  for (double ey : {c.y() - lo.y(), hi.y() - c.y()})
    if (std::isfinite(ey)) distances.push_back(std::abs(ey));
  for (double d : distances)
    if (d < radius) {
      const double t = std::sqrt(radius * radius - d * d);
      for (double s : {-t, t})
        if (s > t0 && s < t1) cuts.push_back(s);
    }
  std::sort(cuts.begin(), cuts.end());
  auto section = [&](double t) {
    const double rho = std::sqrt(std::max(0.0, radius * radius - t * t));
    return disc_rectangle_area(c.x(), c.y(), rho, lo.x(), hi.x(), lo.y(), hi.y());
  };
  // each piece to 1e-11 of its own estimate (a floor of 1e-15 of the sphere for empty pieces),
  // so even a thin sliver is exact to ~1e-9 relative
  const double floor = 1e-15 * model::sphere_volume(radius);
  double volume = 0.0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double a = cuts[k], b = cuts[k + 1];
    if (!(b > a)) continue;
    const double fa = section(a), fb = section(b), fm = section(0.5 * (a + b));
    const double whole = (b - a) / 6.0 * (fa + 4.0 * fm + fb);
    volume += simpson_adaptive(section, a, b, fa, fm, fb, whole, std::max(1e-11 * std::abs(whole), floor), 50);
  }
  return volume;
}

VolumeFraction volume_fraction(const Particles& p, const PeriodicBox& box, const std::vector<ClosePair>& pairs,
                               const Region& region) {
  VolumeFraction out;
  const Vec3 l = region.length();
  out.box_volume = l.x() * l.y() * l.z();
  // periodic images that can reach the region: one period either side
  auto images = [&](int k) { return box.periodic[k] ? 1 : 0; };
  const Vec3 period = box.length();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int sx = -images(0); sx <= images(0); ++sx)
      for (int sy = -images(1); sy <= images(1); ++sy)
        for (int sz = -images(2); sz <= images(2); ++sz) {
          const Vec3 x = p.x[i] + Vec3(sx * period.x(), sy * period.y(), sz * period.z());
          out.solid_volume += sphere_box_volume(x, p.radius[i], region.lo, region.hi);
        }
  for (const ClosePair& c : pairs) {
    if (c.gap >= 0.0) continue;
    const double ra = p.radius[c.a], rb = p.radius[c.b], d = c.distance;
    const Vec3 n = box.minimum_image(p.x[c.b] - p.x[c.a]) / d;
    // centre of the intersection circle, at distance (d^2 + Ra^2 - Rb^2) / (2d) from a
    Vec3 centre = box.wrap(p.x[c.a] + n * ((d * d + ra * ra - rb * rb) / (2.0 * d)));
    bool inside = false;
    for (int sy = -images(1); sy <= images(1) && !inside; ++sy)
      for (int sx = -images(0); sx <= images(0) && !inside; ++sx)
        for (int sz = -images(2); sz <= images(2) && !inside; ++sz) {
          const Vec3 x = centre + Vec3(sx * period.x(), sy * period.y(), sz * period.z());
          inside = (x.array() >= region.lo.array()).all() && (x.array() < region.hi.array()).all();
        }
    if (inside) out.overlap_volume += lens_volume(ra, rb, d);
  }
  out.psi = out.box_volume > 0.0 ? (out.solid_volume - out.overlap_volume) / out.box_volume : 0.0;
  return out;
}

}  // namespace ff::metrics
