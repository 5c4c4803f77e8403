// Size distributions: sampling reproduces each shipped table's mass fractions and d50; mixtures
// meet the fine volume fraction to within one fine particle; the same seed gives the same powder.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/cases/psd.hpp"

namespace ff::cases {
namespace {

const std::string kData = std::string(FINEFLOW_SOURCE_DIR) + "/data/psd/";

double volume(double d) { return std::numbers::pi / 6.0 * d * d * d; }

class ShippedTable : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedTable, LargeSampleReproducesMassFractionsAndD50) {
  const Psd psd = load_psd(kData + GetParam());
  const PsdSampler sampler(psd);
  std::mt19937_64 rng(42);
  std::vector<double> mass(psd.bins.size(), 0.0);
  std::vector<double> all;
  double total = 0.0;
  for (int i = 0; i < 400000; ++i) {
    const double d = sampler.draw(rng);
    all.push_back(d);
    for (std::size_t k = 0; k < psd.bins.size(); ++k)
      if (d >= psd.bins[k].d_min && d <= psd.bins[k].d_max) {
        mass[k] += volume(d);
        break;
      }
    total += volume(d);
  }
  // 1 percentage point per bin: the sampling noise at 4e5 draws is ~0.1 pp
  for (std::size_t k = 0; k < psd.bins.size(); ++k)
    EXPECT_NEAR(100.0 * mass[k] / total, 100.0 * psd.bins[k].mass_fraction, 1.0) << "bin " << k;
  // sample d50 (mass median) against the table's, 1%
  std::sort(all.begin(), all.end());
  double acc = 0.0, d50 = 0.0;
  for (double d : all) {
    acc += volume(d);
    if (acc >= 0.5 * total) { d50 = d; break; }
  }
  EXPECT_NEAR(d50, psd.d50(), 0.01 * psd.d50());
}

INSTANTIATE_TEST_SUITE_P(Tables, ShippedTable,
                         ::testing::Values("baseline.csv", "fines.csv", "pda.csv", "pdb.csv", "pdc.csv"));

TEST(Psd, BaselineHasTheStudyD50AndRange) {
  const Psd psd = load_psd(kData + "baseline.csv");
  EXPECT_NEAR(psd.d50() * 1e6, 89.0, 0.3);  // docs/study.md: d50 = 89 um; 5 um bins, uniform within, shift it slightly
  EXPECT_DOUBLE_EQ(psd.bins.front().d_min, 45e-6);
  EXPECT_DOUBLE_EQ(psd.bins.back().d_max, 150e-6);
}

TEST(Psd, MixtureMeetsPsiWithinOneFineParticle) {
  const Psd coarse = load_psd(kData + "baseline.csv");
  const Psd fine = load_psd(kData + "fines.csv");
  const double total = 0.4 * std::pow(700e-6, 3);
  for (double psi : {0.0, 0.005, 0.015, 0.038, 0.2}) {
    std::mt19937_64 rng(7);
    const Mixture m = mix_powders(coarse, fine, psi, total, rng);
    const double one_fine = volume(40e-6) / (m.coarse_volume + m.fine_volume);
    EXPECT_NEAR(m.psi(), psi, one_fine) << "psi " << psi;
    if (psi == 0.0) {
      EXPECT_EQ(std::count(m.species.begin(), m.species.end(), 1), 0);
    }
    EXPECT_GE(m.coarse_volume + m.fine_volume, total * (1.0 - psi));
  }
}

TEST(Psd, SameSeedSameParticlesOtherSeedOthers) {
  const Psd coarse = load_psd(kData + "baseline.csv");
  const Psd fine = load_psd(kData + "fines.csv");
  std::mt19937_64 a(3), b(3), c(4);
  const Mixture ma = mix_powders(coarse, fine, 0.02, 1e-10, a);
  const Mixture mb = mix_powders(coarse, fine, 0.02, 1e-10, b);
  const Mixture mc = mix_powders(coarse, fine, 0.02, 1e-10, c);
  EXPECT_EQ(ma.diameters, mb.diameters);
  EXPECT_EQ(ma.species, mb.species);
  EXPECT_NE(ma.diameters, mc.diameters);
}

TEST(Psd, BadTablesAreRefusedNamingTheProblem) {
  EXPECT_THROW(parse_psd("d_min_um,d_max_um,mass_percent\n20,40,90\n", "t"), std::invalid_argument);
  EXPECT_THROW(parse_psd("opening,percent\n20,100\n", "t"), std::invalid_argument);
  EXPECT_THROW(parse_psd("d_min_um,d_max_um,mass_percent\n40,20,100\n", "t"), std::invalid_argument);
  EXPECT_THROW(load_psd("/nonexistent.csv"), std::invalid_argument);
  try {
    parse_psd("d_min_um,d_max_um,mass_percent\n20,40,90\n", "mine.csv");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mine.csv: mass percentages sum to 90"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ff::cases
