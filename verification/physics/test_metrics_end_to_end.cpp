// End to end at smoke scale: each case type runs from its example case file,
// `fineflow metrics` measures it, and the metrics lie in physical ranges; the same seed gives
// identical metrics at 1 and 2 threads (checked on the escape test, the cheapest run: a
// 2-thread spreading run of 95 particles takes minutes on the shared 2-core machine).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/io/json_reader.hpp"

namespace {

namespace fs = std::filesystem;
using ff::io::json;

fs::path run_and_measure(const std::string& example, int threads) {
  const fs::path dir = fs::temp_directory_path() / ("fineflow_e2e_" + example + "_t" + std::to_string(threads));
  fs::remove_all(dir);
  const std::string bin = FINEFLOW_BINARY, log = (dir.string() + ".log");
  const std::string run = bin + " run " + FINEFLOW_SOURCE_DIR + "/examples/cases/" + example + ".json --out " +
                          dir.string() + " --threads " + std::to_string(threads) + " > " + log + " 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(run.c_str())), 0) << run;
  const std::string measure = bin + " metrics " + dir.string() + " >> " + log + " 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(measure.c_str())), 0) << measure;
  return dir;
}

json metrics_of(const fs::path& dir) { return json::parse(std::ifstream(dir / "metrics.json")); }

double value(const json& doc, const std::string& name, const std::string& stage) {
  for (const json& m : doc["metrics"])
    if (m["name"] == name && m["stage"] == stage) {
      if (m["value"].is_null()) throw std::runtime_error(name + "@" + stage + " is null: " + m["note"].dump());
      return m["value"].get<double>();
    }
  throw std::runtime_error("no metric " + name + "@" + stage);
}

// The example's smoke pile holds 1.25x the smoke default's powder (pile_volume_factor 0.5): with
// the default the blade runs out of powder after about 0.8 mm, which leaves the sampling region
// (from the pile's front to one pile length behind the blade) empty or a few tens of um long,
// and whether it exists then depends on rounding. With 0.5 it ends near 1.2 mm.
TEST(MetricsEndToEnd, SpreadingSmokeInPhysicalRanges) {
  const json one = metrics_of(run_and_measure("spreading_smoke", 1));
  EXPECT_EQ(one["missing_stages"], json::array());
  EXPECT_EQ(one["stages"].size(), 8u);  // deposited, blade_1..6, final
  for (const std::string stage : {"deposited", "blade_3"}) {
    EXPECT_GT(value(one, "gamma_f", stage), 50.0) << stage;  // paper: 200-500 at the start
    EXPECT_LT(value(one, "gamma_f", stage), 2000.0) << stage;
    EXPECT_GT(value(one, "gamma_e", stage), 1e-4) << stage;  // paper: 5e-4 to 1.2e-3
    EXPECT_LT(value(one, "gamma_e", stage), 1e-2) << stage;
    EXPECT_GT(value(one, "req_mean", stage), 5e-6) << stage;  // paper: 14.5-18.5 um
    EXPECT_LT(value(one, "req_mean", stage), 40e-6) << stage;
    EXPECT_GE(value(one, "comoving_fraction", stage), 0.0);
    EXPECT_LE(value(one, "comoving_fraction", stage), 1.0);
  }
  EXPECT_GT(value(one, "lambda", "deposited"), 1.0);  // Psi = 2%: more coarse than fine particles
  const double psi = value(one, "psi", "final");
  EXPECT_GT(psi, 0.0);
  EXPECT_LT(psi, 0.75);
  EXPECT_GE(value(one, "coverage", "final"), 0.0);
  EXPECT_LE(value(one, "coverage", "final"), 1.0);
}

TEST(MetricsEndToEnd, EscapeMatchesEq12AndIsThreadIndependent) {
  const json one = metrics_of(run_and_measure("escape", 1));
  EXPECT_EQ(value(one, "escape_bracket_consistent", "final"), 1.0);
  EXPECT_LT(std::abs(value(one, "critical_radius_relative_error", "final")), 0.01);
  const json two = metrics_of(run_and_measure("escape", 2));
  EXPECT_EQ(one["metrics"], two["metrics"]);
  EXPECT_EQ(one["series"], two["series"]);
}

TEST(MetricsEndToEnd, ReposeSmokeAngleInRange) {
  const json m = metrics_of(run_and_measure("repose_smoke", 1));
  for (const char* name : {"repose_angle_fit", "repose_angle_2h_d"}) {
    EXPECT_GT(value(m, name, "final"), 5.0) << name;
    EXPECT_LT(value(m, name, "final"), 75.0) << name;
  }
  EXPECT_GT(value(m, "heap_height", "final"), 0.0);
}

TEST(MetricsEndToEnd, TapOffSmokeInRange) {
  const json m = metrics_of(run_and_measure("tapoff_smoke", 1));
  const double f = value(m, "adhered_fraction", "final");
  EXPECT_GE(f, 0.0);
  EXPECT_LE(f, 1.0);
  // the energy criterion (Eq. 12) lets no particle much above r = 10 um adhere (paper: d <= 27 um)
  EXPECT_LT(value(m, "largest_adhered_diameter", "final"), 40e-6);
}

}  // namespace
