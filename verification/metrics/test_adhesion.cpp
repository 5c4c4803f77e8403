// Escape and tap-off classification on hand-built snapshots.
#include <gtest/gtest.h>

#include "core/metrics/adhesion.hpp"
#include "lattice.hpp"

namespace {

using ff::Vec3;
using namespace ff::metrics;

TEST(Adhesion, WithinZmaxOfThePlateAdheres) {
  ff::Wall plate;
  plate.name = "bed";
  plate.point = Vec3(0, 0, -5e-6);  // the plate moved away by 5 um
  ff::Particles p;
  const double r = 10e-6;  // zmax = 2.5 um
  for (double gap : {0.0, 2.4e-6, 2.6e-6, 1e-3, -1e-9}) fftest::add_sphere(p, Vec3(p.size() * 1e-4, 0, -5e-6 + r + gap), r);
  const auto a = adhered_to(p, plate);
  EXPECT_EQ(std::vector<char>(a.begin(), a.end()), (std::vector<char>{1, 1, 0, 0, 1}));
  plate.active = false;
  for (char f : adhered_to(p, plate)) EXPECT_EQ(f, 0);  // a removed plate holds nothing
}

TEST(Adhesion, EscapeBracket) {
  const EscapeBracket b = escape_bracket({4e-6, 6e-6, 8e-6, 10e-6, 12e-6, 9e-6}, {1, 1, 1, 0, 0, 0});
  EXPECT_DOUBLE_EQ(b.largest_adhering, 8e-6);
  EXPECT_DOUBLE_EQ(b.smallest_escaping, 9e-6);
  EXPECT_DOUBLE_EQ(b.critical, 8.5e-6);
  EXPECT_TRUE(b.consistent);
  EXPECT_FALSE(escape_bracket({4e-6, 6e-6, 8e-6}, {1, 0, 1}).consistent);
  EXPECT_TRUE(std::isnan(escape_bracket({4e-6, 6e-6}, {1, 1}).critical));
}

TEST(Adhesion, TapOffSizeDistribution) {
  ff::Particles p;
  const std::vector<double> d{10e-6, 15e-6, 22e-6, 30e-6, 5e-6};
  for (double x : d) fftest::add_sphere(p, Vec3(p.size() * 1e-4, 0, 1), 0.5 * x);
  const TapOff t = tap_off(p, {1, 0, 1, 0, 1}, {5e-6, 20e-6, 25e-6, 37e-6});
  EXPECT_EQ(t.adhered, 3);
  EXPECT_DOUBLE_EQ(t.fraction, 0.6);
  EXPECT_DOUBLE_EQ(t.largest_adhered_diameter, 22e-6);
  const std::vector<double> centres{12.5e-6, 22.5e-6, 31e-6};
  ASSERT_EQ(t.bin_centre.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(t.bin_centre[k], centres[k], 1e-18);
  EXPECT_EQ(t.adhered_count, (std::vector<double>{2, 1, 0}));
  EXPECT_EQ(t.total_count, (std::vector<double>{3, 1, 1}));
}

}  // namespace
