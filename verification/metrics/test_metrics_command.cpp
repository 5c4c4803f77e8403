// `fineflow metrics RUN_DIR` on hand-built run folders: the names and values it writes, missing
// stages skipped, and a corrupt snapshot refused with a message naming the file and row.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "core/cases/case_file.hpp"
#include "core/io/json_shapes.hpp"
#include "core/io/snapshot.hpp"
#include "core/measure/run_metrics.hpp"
#include "core/model/calibration.hpp"
#include <random>
#include <set>
#include "verification/test_support.hpp"

namespace {

namespace fs = std::filesystem;
using ff::Vec3;
using ff::io::json;
using ff::io::vec3_json;  // headers written as the core writes them
using ff::test_support::kPi;
constexpr double kG = 9.81, kA = 1.6e-19, kZ0 = 0.7e-9;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fineflow_metrics_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir / "snapshots");
  return dir;
}

int run_binary(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string(FINEFLOW_BINARY) + " " + args + " > " + log.string() + " 2>&1";
  return WEXITSTATUS(std::system(cmd.c_str()));
}

std::string read_text(const fs::path& f) {
  std::ifstream in(f);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

double mass(double r) { return 4.0 / 3.0 * kPi * r * r * r * 5500.0; }

struct Folder {
  fs::path dir;
  ff::cases::CaseFile c;
  std::vector<ff::io::SnapshotParticle> rows;

  void add(double r, const Vec3& x, int species = 0, const Vec3& v = Vec3::Zero()) {
    rows.push_back({std::int64_t(rows.size()), species, r, mass(r), x, v, Vec3::Zero()});
  }
  std::string status;
  json stages = json::array();  // as a run lists them in run.json when it writes them

  void write_case(const std::string& run_status = "completed") {
    std::ofstream(dir / "case.json") << c.canonical.dump(2);
    status = run_status;
    write_record();
  }
  void write_record() const {
    std::ofstream(dir / "run.json") << json{{"solver", "yade"}, {"status", status}, {"case_id", c.case_id},
                                            {"stages", stages}}.dump();
  }
  void snapshot(const std::string& stage, const json& walls, const Vec3& lo, const Vec3& hi, std::array<bool, 3> periodic) {
    ff::io::Snapshot s;
    s.header = {{"format", "fineflow-snapshot"}, {"version", 1}, {"solver", "core"}, {"stage", stage},
                {"time", 0.0}, {"step", 0}, {"box", {{"lo", vec3_json(lo)}, {"hi", vec3_json(hi)}, {"periodic", periodic}}},
                {"walls", walls}, {"species", {"coarse", "fine"}}};
    s.particles = rows;
    ff::io::write_snapshot((dir / "snapshots" / (stage + ".csv")).string(), s);
    rows.clear();
    stages.push_back(stage);
    write_record();
  }
};

const json* find_metric(const json& doc, const std::string& name, const std::string& stage) {
  for (const json& m : doc["metrics"])
    if (m["name"] == name && m["stage"] == stage) return &m;
  return nullptr;
}
double value(const json& doc, const std::string& name, const std::string& stage) {
  const json* m = find_metric(doc, name, stage);
  if (!m) throw std::runtime_error("no metric " + name + " at " + stage);
  if ((*m)["value"].is_null()) throw std::runtime_error(name + " at " + stage + " is null: " + (*m)["note"].dump());
  return (*m)["value"].get<double>();
}

// The line of `fineflow metrics`' headline text that names metric@stage ("" if none).
std::string headline_line(const std::string& text, const std::string& key) {
  const std::string start = "  " + key + " ";
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    if (text.compare(at, start.size(), start) == 0) return text.substr(at, end - at);
    at = end + 1;
  }
  return "";
}
// The headline's value column for a metric, as it prints it (%.4g, lengths in um).
std::string printed(double v) {
  char text[64];
  std::snprintf(text, sizeof text, " %.4g ", v);
  return text;
}

json blade_wall(const ff::cases::SpreadingCase& s, double front_x) {
  return {{"name", "blade"}, {"type", "box"},
          {"center", vec3_json(Vec3(front_x - 0.5 * s.blade_thickness, 0.5 * s.width, 0.5 * (s.blade_gap + s.blade_height)))},
          {"half_extents", vec3_json(Vec3(0.5 * s.blade_thickness, 0.5 * s.width, 0.5 * (s.blade_height - s.blade_gap)))},
          {"velocity", {s.blade_speed, 0, 0}}, {"active", true}};
}
json bed_wall() {
  return {{"name", "bed"}, {"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 1}}, {"velocity", {0, 0, 0}}, {"active", true}};
}

// A smoke spreading case 6 d50 wide: `deposited` holds a hand-built pile, `final` a monolayer
// lattice (spacing 2 d50, radius d50 (1 + 1e-6): its neighbours and the bed overlap it slightly,
// centres at z = d50) filling the sampling region, which is 4 lattice periods long; the blade
// stages are missing.
Folder spreading_folder(const std::string& name) {
  Folder f;
  f.dir = scratch(name);
  json doc = {{"case_type", "spreading"}, {"scale", "smoke"}};
  const double d50 = ff::cases::parse_case(doc).as<ff::cases::SpreadingCase>()->powder.d50;
  const double p = 2.0 * d50;
  doc["geometry"] = {{"width", 3.0 * p}};
  f.c = ff::cases::parse_case(doc);
  f.write_case();
  const ff::cases::SpreadingCase& s = *f.c.as<ff::cases::SpreadingCase>();
  const Vec3 lo(-s.blade_thickness, 0.0, 0.0), hi(s.bed_length, s.width, s.blade_height);

  // deposited: a pair 1 nm apart, one coarse particle on the bed (1 nm overlap), one fine alone,
  // one coarse particle behind the blade's front face (x < 0: not in the pile)
  f.add(40e-6, Vec3(100e-6, 100e-6, 200e-6), 0, Vec3(0.03, 0, 0));
  f.add(30e-6, Vec3(100e-6 + 70e-6 + 1e-9, 100e-6, 200e-6), 0, Vec3(0.03, 0, 0));
  f.add(35e-6, Vec3(250e-6, 150e-6, 35e-6 - 1e-9));
  f.add(12e-6, Vec3(300e-6, 100e-6, 300e-6), 1);
  f.add(35e-6, Vec3(-200e-6, 100e-6, 300e-6));
  f.snapshot("deposited", {bed_wall(), blade_wall(s, 0.0)}, lo, hi, {false, true, false});

  // final: the lattice from one period before the region to one after it
  const double r = d50 * (1.0 + 1e-6);
  for (int i = -1; i < 5; ++i)
    for (int j = 0; j < 3; ++j) f.add(r, Vec3(s.pile_length + (i + 0.5) * p, (j + 0.5) * p, d50));
  const double back = s.pile_length + 4.0 * p + s.sampling_trailing_margin;
  f.snapshot("final", {bed_wall(), blade_wall(s, back + s.blade_thickness)}, lo, hi, {false, true, false});
  return f;
}

TEST(MetricsCommand, SpreadingFolderNamesAndValues) {
  const Folder f = spreading_folder("spreading");
  const fs::path log = f.dir / "log.txt";
  ASSERT_EQ(run_binary("metrics " + f.dir.string(), log), 0) << read_text(log);
  const json doc = json::parse(std::ifstream(f.dir / "metrics.json"));
  EXPECT_EQ(doc["format"], "fineflow-metrics");
  EXPECT_EQ(doc["version"], 1);
  EXPECT_EQ(doc["case_id"], f.c.case_id);
  EXPECT_EQ(doc["case_type"], "spreading");
  EXPECT_EQ(doc["solver"], "yade");  // from run.json
  EXPECT_FALSE(doc["code_version"].get<std::string>().empty());
  EXPECT_EQ(doc["stages"], json({"deposited", "final"}));
  EXPECT_EQ(doc["missing_stages"], json({"blade_1", "blade_2", "blade_3", "blade_4", "blade_5", "blade_6"}));

  // deposited, by hand: the pair (Req = 40*30/70 um) and the bed contact (Req = R = 35 um)
  const double req = 40e-6 * 30e-6 / 70e-6, rbed = 35e-6;
  auto force = [](double q) { return kA * q / (6 * kZ0 * kZ0); };
  auto well = [](double q) { return kA * q / (12 * kZ0) + kA * q / 6 * (1 / kZ0 - 4 / q); };
  const double weight = (mass(40e-6) + mass(30e-6) + mass(35e-6) + mass(12e-6)) * kG;
  const double potential = ((mass(40e-6) + mass(30e-6)) * 200e-6 + mass(35e-6) * (35e-6 - 1e-9) + mass(12e-6) * 300e-6) * kG;
  EXPECT_NEAR(value(doc, "gamma_f", "deposited") / ((force(req) + force(rbed)) / weight), 1.0, 1e-9);
  EXPECT_NEAR(value(doc, "gamma_e", "deposited") / ((well(req) + well(rbed)) / potential), 1.0, 1e-9);
  EXPECT_EQ(value(doc, "pile_particles", "deposited"), 4);
  EXPECT_EQ(value(doc, "vdw_interactions", "deposited"), 2);
  EXPECT_EQ(value(doc, "req_count", "deposited"), 2);
  EXPECT_NEAR(value(doc, "req_mean", "deposited"),
              std::exp(0.5 * (std::log(req) + std::log(rbed)) + 0.125 * std::pow(std::log(rbed / req), 2)), 1e-15);
  // pairs only (the value compared with the paper): the one pair, too few for a fit
  EXPECT_EQ(value(doc, "req_pairs_count", "deposited"), 1);
  ASSERT_NE(find_metric(doc, "req_pairs_mean", "deposited"), nullptr);
  EXPECT_TRUE((*find_metric(doc, "req_pairs_mean", "deposited"))["value"].is_null());
  EXPECT_DOUBLE_EQ(value(doc, "lambda", "deposited"), 3.0);
  EXPECT_DOUBLE_EQ(value(doc, "comoving_fraction", "deposited"), 0.5);

  // final: psi = (pi/6)(1 + 1e-6)^3 of the lattice (the caps beyond the box and the lenses are
  // below 1e-12), alpha = 4 neighbours + the bed, the rays' closed form (offsets +-d50/4 and
  // +-3 d50/4 from the centres: 4 of 16 rays miss), no fines for PI
  const double d50 = f.c.as<ff::cases::SpreadingCase>()->powder.d50, p = 2.0 * d50, r = d50 * (1.0 + 1e-6);
  EXPECT_NEAR(value(doc, "sampling_length", "final"), 4.0 * p, 1e-15);
  EXPECT_NEAR(value(doc, "psi", "final"), kPi / 6.0 * std::pow(1.0 + 1e-6, 3), 1e-9);
  EXPECT_DOUBLE_EQ(value(doc, "alpha_range", "final"), 5.0);  // every neighbour overlaps: the two sets agree
  EXPECT_DOUBLE_EQ(value(doc, "alpha_overlap", "final"), 5.0);
  EXPECT_DOUBLE_EQ(value(doc, "coverage", "final"), 0.75);
  {
    const double q = d50 / 4.0, n = 16.0 * 12.0;  // 16 x 12 rays: 12 lattice cells of 16
    const double h1 = d50 + std::sqrt(r * r - 2.0 * q * q);
    const double h2 = d50 + std::sqrt(r * r - 10.0 * q * q);
    const double mean = (4 * h1 + 8 * h2) / 16.0;
    const double ss = 12.0 * (4 * std::pow(h1 - mean, 2) + 8 * std::pow(h2 - mean, 2) + 4 * mean * mean);
    EXPECT_NEAR(value(doc, "xi", "final"), std::sqrt(ss / (n - 1)) / d50, 1e-9);
    EXPECT_NEAR(value(doc, "top_mean", "final") / mean, 1.0, 1e-9);
  }
  for (const char* name : {"pi", "pi_uncorrected", "pi_uncorrected_uniform", "pi_uncorrected_uniform_sd"}) {
    const json* pi = find_metric(doc, name, "final");
    ASSERT_NE(pi, nullptr) << name;
    EXPECT_TRUE((*pi)["value"].is_null()) << name;
    EXPECT_NE((*pi)["note"].get<std::string>().find("fewer than 3 fine"), std::string::npos) << name;
  }
  const json* gamma = find_metric(doc, "gamma_f", "final");
  ASSERT_NE(gamma, nullptr);
  EXPECT_TRUE((*gamma)["value"].is_null());  // nothing left ahead of the blade

  // every entry is well formed, and (name, stage) unique
  std::set<std::string> keys;
  for (const json& m : doc["metrics"]) {
    for (const char* k : {"name", "stage", "value", "unit"}) EXPECT_TRUE(m.contains(k)) << m.dump();
    if (m["value"].is_null()) {
      EXPECT_TRUE(m.contains("note")) << m.dump();
    }
    EXPECT_TRUE(keys.insert(m["name"].get<std::string>() + "@" + m["stage"].get<std::string>()).second);
  }
  bool histogram = false;
  for (const json& s : doc["series"])
    if (s["name"] == "req_histogram" && s["stage"] == "deposited") {
      histogram = true;
      EXPECT_EQ(s["x"].size(), s["value"].size());
      EXPECT_EQ(s["x_unit"], "m");
    }
  EXPECT_TRUE(histogram);

  // what the command prints: the headline values of a spreading run, each by metric@stage, as
  // metrics.json has them (lengths in um), an undefined one with its note
  const std::string text = read_text(log);
  for (const char* key : {"psi", "xi", "coverage", "alpha_range"})
    EXPECT_NE(headline_line(text, std::string(key) + "@final").find(printed(value(doc, key, "final"))), std::string::npos)
        << key << "\n" << text;
  EXPECT_NE(headline_line(text, "top_mean@final").find(printed(value(doc, "top_mean", "final") * 1e6) + "um"),
            std::string::npos) << text;
  for (const char* key : {"gamma_f", "gamma_e", "lambda"})
    EXPECT_NE(headline_line(text, std::string(key) + "@deposited").find(printed(value(doc, key, "deposited"))),
              std::string::npos) << key << "\n" << text;
  EXPECT_NE(headline_line(text, "pi_uncorrected@final").find("[undefined: fewer than 3 fine"), std::string::npos) << text;
  EXPECT_NE(headline_line(text, "req_pairs_mean@deposited").find("[undefined: "), std::string::npos) << text;
  // without the final snapshot its values are said to be missing, not left out
  json partial = doc;
  partial["metrics"] = json::array();
  for (const json& m : doc["metrics"])
    if (m["stage"] != "final") partial["metrics"].push_back(m);
  partial["missing_stages"].push_back("final");
  EXPECT_NE(headline_line(ff::measure::headline_text(f.c, partial), "psi@final").find("[not measured: no final snapshot]"),
            std::string::npos) << ff::measure::headline_text(f.c, partial);
}

// blade_1 by hand: a simple cubic lattice of spheres d50/8 in radius (one layer per slice of
// d50/4), six layers across the windows at the blade, the lower three at rest and the upper three
// moving at the blade's speed; the blade is d50 thick, so both windows hold whole lattice periods.
TEST(MetricsCommand, SpreadingBladeStageFlowByHand) {
  Folder f;
  f.dir = scratch("blade_flow");
  json doc = {{"case_type", "spreading"}, {"scale", "smoke"}};
  const double d50 = ff::cases::parse_case(doc).as<ff::cases::SpreadingCase>()->powder.d50;
  doc["geometry"] = {{"width", 6.0 * d50}};
  doc["blade"] = {{"thickness", d50}};
  f.c = ff::cases::parse_case(doc);
  f.write_case();
  const ff::cases::SpreadingCase& s = *f.c.as<ff::cases::SpreadingCase>();
  const Vec3 lo(-s.blade_thickness, 0.0, 0.0), hi(s.bed_length, s.width, s.blade_height);
  const double r = d50 / 8.0, front = 1.3 * d50;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 24; ++j)
      for (int k = 0; k < 6; ++k)
        f.add(r, Vec3(front - 1.5 * d50 + (2 * i + 1) * r, (2 * j + 1) * r, (2 * k + 1) * r), 0,
              Vec3(k >= 3 ? s.blade_speed : 0.0, 0, 0));
  f.snapshot("blade_1", {bed_wall(), blade_wall(s, front)}, lo, hi, {false, true, false});
  const fs::path log = f.dir / "log.txt";
  ASSERT_EQ(run_binary("metrics " + f.dir.string(), log), 0) << read_text(log);
  const json out = json::parse(std::ifstream(f.dir / "metrics.json"));
  // u/V: 0 in the slices of mid-height 5 r and below, 1 from 7 r: half-way at 6 r
  EXPECT_NEAR(value(out, "shear_band_height", "blade_1") / (6 * r), 1.0, 1e-12);
  EXPECT_NEAR(value(out, "gap_solid_height", "blade_1") / (kPi / 6 * 12 * r), 1.0, 1e-9);
  EXPECT_NEAR(value(out, "gap_passed_height", "blade_1") / (kPi / 6 * 6 * r), 1.0, 1e-9);
  int profiles = 0;
  for (const json& series : out["series"])
    if (series["stage"] == "blade_1" && series["name"].get<std::string>().rfind("flow_", 0) == 0) {
      ++profiles;
      ASSERT_EQ(series["x"].size(), std::size_t(std::ceil(2 * s.blade_gap / (d50 / 4)))) << series["name"];
      if (series["name"].get<std::string>().find("solid_fraction") != std::string::npos)
        EXPECT_NEAR(series["value"][2].get<double>(), kPi / 6, 1e-9) << series["name"];
    }
  EXPECT_EQ(profiles, 4);
}

TEST(MetricsCommand, CorruptSnapshotIsAClearError) {
  const Folder f = spreading_folder("corrupt");
  {
    std::ofstream out(f.dir / "snapshots" / "final.csv", std::ios::app);
    out << "17,0,1e-5,not-a-number\n";
  }
  const fs::path log = f.dir / "log.txt";
  EXPECT_EQ(run_binary("metrics " + f.dir.string() + " --out " + (f.dir / "m.json").string(), log), 2);
  const std::string text = read_text(log);
  EXPECT_NE(text.find("final.csv:"), std::string::npos) << text;
  EXPECT_NE(text.find("expected 13 comma-separated values"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(f.dir / "m.json"));
}

TEST(MetricsCommand, MissingCaseFileNamesIt) {
  const fs::path dir = scratch("nocase");
  EXPECT_THROW(ff::measure::run_metrics(dir.string()), ff::io::InputError);
  try {
    ff::measure::run_metrics(dir.string());
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("case.json"), std::string::npos) << e.what();
  }
}

TEST(MetricsCommand, SceneGammaAndContacts) {
  Folder f;
  f.dir = scratch("scene");
  const json doc = {{"case_type", "scene"},
                    {"domain", {{"lo", {0, 0, 0}}, {"hi", {"400 um", "400 um", "400 um"}}, {"periodic", {false, true, false}}}},
                    {"duration", "0.01 ms"},
                    {"particles", {{{"radius", "20 um"}, {"position", {"100 um", "100 um", "20 um"}}}}},
                    {"walls", {{{"type", "plane"}, {"name", "floor"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 1}}}}}};
  f.c = ff::cases::parse_case(doc);
  f.write_case();
  const double r = 20e-6;
  f.add(r, Vec3(100e-6, 100e-6, r - 1e-9));  // on the floor, touching the second
  f.add(r, Vec3(100e-6 + 2 * r - 1e-9, 100e-6, r - 1e-9));
  f.add(r, Vec3(300e-6, 100e-6, 200e-6));  // alone
  const json floor = {{"name", "floor"}, {"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 1}}, {"velocity", {0, 0, 0}}, {"active", true}};
  f.snapshot("final", json::array({floor}), Vec3(0, 0, 0), Vec3(400e-6, 400e-6, 400e-6), {false, true, false});
  const json out = ff::measure::run_metrics(f.dir.string());
  const double force = kA / (6 * kZ0 * kZ0) * (r / 2 + 2 * r);  // one pair (R/2), two on the floor (R)
  EXPECT_NEAR(value(out, "gamma_f", "final") / (force / (3 * mass(r) * kG)), 1.0, 1e-9);
  EXPECT_NEAR(value(out, "mean_contact_count", "final"), 4.0 / 3.0, 1e-15);  // (2 + 2 + 0) / 3
}

TEST(MetricsCommand, SceneSlabSolidFraction) {
  Folder f;
  f.dir = scratch("scene_slab");
  const json doc = {{"case_type", "scene"},
                    {"domain", {{"lo", {0, 0, 0}}, {"hi", {"400 um", "400 um", "400 um"}}, {"periodic", {false, true, false}}}},
                    {"duration", "0.01 ms"},
                    {"particles", {{{"radius", "20 um"}, {"position", {"200 um", "200 um", "20 um"}}}}},
                    {"walls", {{{"type", "plane"}, {"name", "floor"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 1}}}}}};
  f.c = ff::cases::parse_case(doc);
  f.write_case();
  const double r = 20e-6, side = 400e-6;
  f.add(r, Vec3(200e-6, 200e-6, r));  // on the floor: the bed is 2r high, the slab 0.4r..1.4r
  const json floor = {{"name", "floor"}, {"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 1}}, {"velocity", {0, 0, 0}}, {"active", true}};
  f.snapshot("final", json::array({floor}), Vec3(0, 0, 0), Vec3(side, side, side), {false, true, false});
  const json out = ff::measure::run_metrics(f.dir.string());
  // the sphere between -0.6r and +0.4r of its centre: pi (r^2 z - z^3 / 3) over that range
  auto below = [&](double z) { return kPi * (r * r * z - z * z * z / 3.0); };
  const double expected = (below(0.4 * r) - below(-0.6 * r)) / (side * side * r);
  EXPECT_NEAR(value(out, "slab_solid_fraction", "final") / expected, 1.0, 1e-9);
}

TEST(MetricsCommand, ReposeFolderAngle) {
  Folder f;
  f.dir = scratch("repose");
  f.c = ff::cases::parse_case({{"case_type", "repose"}, {"scale", "quick"}});
  f.write_case();
  // a 30 degree cone of base radius 600 um (tops on its surface), the cylinder lifted above it
  const double base = 600e-6, r = 20e-6, t = std::tan(30.0 / 180.0 * kPi);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 6000; ++k) {
    const double rr = base * std::sqrt(u(rng)), a = 2 * kPi * u(rng);
    f.add(r, Vec3(rr * std::cos(a), rr * std::sin(a), std::max(r, (base - rr) * t - r)));
  }
  const json cylinder = {{"name", "cylinder"}, {"type", "cylinder"}, {"center", {0, 0, 1e-3}}, {"radius", 200e-6},
                         {"height", 1e-3}, {"velocity", {0, 0, 0}}, {"active", true}};
  f.snapshot("final", {bed_wall(), cylinder}, Vec3(-1e-3, -1e-3, 0), Vec3(1e-3, 1e-3, 2e-3), {false, false, false});
  const json out = ff::measure::run_metrics(f.dir.string());
  EXPECT_NEAR(value(out, "repose_angle_fit", "final"), 30.0, 1.0);
  // atan(2H/D) takes the foot particles' outer edge: biased low by about atan's change for
  // D -> D + 2R (0.8 deg for R = 20 um on a 600 um base)
  EXPECT_NEAR(value(out, "repose_angle_2h_d", "final"), 30.0, 2.0);
  EXPECT_NEAR(value(out, "heap_height", "final"), base * t, 2 * r);
  EXPECT_EQ(out["missing_stages"], json::array());
  const std::string text = ff::measure::headline_text(f.c, out);
  EXPECT_NE(headline_line(text, "repose_angle_2h_d@final").find(printed(value(out, "repose_angle_2h_d", "final")) + "deg"),
            std::string::npos) << text;
  EXPECT_NE(headline_line(text, "repose_angle_fit@final").find(printed(value(out, "repose_angle_fit", "final"))),
            std::string::npos) << text;
}

TEST(MetricsCommand, EscapeFolderBracketAgainstEq12) {
  Folder f;
  f.dir = scratch("escape");
  f.c = ff::cases::parse_case({{"case_type", "adhesion"}, {"mode", "escape"}, {"scale", "smoke"},
                            {"escape", {{"radii", {"5 um", "10 um", "15 um", "20 um"}}, {"refine_rounds", 1}}}});
  f.write_case();
  const double rc = ff::model::critical_radius_from_cutoff(0.7e-9, 1.6e-19, 5500.0, 9.81);  // about 10 um
  // each round: the particles that adhere sit at zero gap, the others are far away
  auto round = [&](const std::string& stage, const std::vector<double>& radii) {
    for (double r : radii) f.add(r, Vec3(f.rows.size() * 1e-3, 0, r + (r <= rc ? 0.0 : 1e-3)));
    f.snapshot(stage, json::array({bed_wall()}), Vec3(0, 0, 0), Vec3(1, 1, 1), {false, false, false});
  };
  round("round_0", {5e-6, 10e-6, 15e-6, 20e-6});
  round("round_1", {8e-6, 9e-6, 10.5e-6, 11e-6, 12e-6});
  round("final", {8e-6, 9e-6, 10.5e-6, 11e-6, 12e-6});
  const json out = ff::measure::run_metrics(f.dir.string());
  ASSERT_GT(rc, 10e-6);
  ASSERT_LT(rc, 10.5e-6);
  EXPECT_DOUBLE_EQ(value(out, "escape_largest_adhering_radius", "final"), 10e-6);
  EXPECT_DOUBLE_EQ(value(out, "escape_smallest_escaping_radius", "final"), 10.5e-6);
  EXPECT_DOUBLE_EQ(value(out, "critical_radius", "final"), 10.25e-6);
  EXPECT_NEAR(value(out, "critical_radius_analytic", "final"), rc, 1e-15);
  EXPECT_NEAR(value(out, "critical_radius_relative_error", "final"), 10.25e-6 / rc - 1.0, 1e-12);
  EXPECT_EQ(value(out, "escape_bracket_consistent", "final"), 1.0);
  const std::string text = ff::measure::headline_text(f.c, out);
  EXPECT_NE(headline_line(text, "critical_radius@final").find(" 10.25 um "), std::string::npos) << text;
  EXPECT_NE(headline_line(text, "critical_radius_relative_error@final")
                .find(printed(value(out, "critical_radius_relative_error", "final"))), std::string::npos) << text;
  EXPECT_EQ(headline_line(text, "adhered_fraction@final"), "") << text;  // the tap-off's
  int rounds = 0;
  for (const json& s : out["series"])
    if (s["name"] == "escape_adhered") {
      ++rounds;
      if (s["stage"] == "round_0") {
        EXPECT_EQ(s["value"], json({1.0, 1.0, 0.0, 0.0}));
      }
    }
  EXPECT_EQ(rounds, 3);
}

TEST(MetricsCommand, TapOffFolderOfAFailedRun) {
  Folder f;
  f.dir = scratch("tapoff");
  f.c = ff::cases::parse_case({{"case_type", "adhesion"}, {"mode", "tapoff"}, {"scale", "smoke"}});
  f.write_case("failed");  // measured all the same, on the stages it wrote
  const double plate = -14e-6;  // moved away by 14 um
  // diameters 10 and 22 um adhere (gap 0.1 R), 15 and 60 um have left (gap 0.5 R)
  for (auto [d, stays] : {std::pair{10e-6, true}, {15e-6, false}, {22e-6, true}, {60e-6, false}})
    f.add(0.5 * d, Vec3(f.rows.size() * 1e-3, 0, plate + 0.5 * d * (stays ? 1.1 : 1.5)));
  json bed = bed_wall();
  bed["point"] = {0, 0, plate};
  f.snapshot("final", json::array({bed}), Vec3(0, 0, -1), Vec3(1, 1, 1), {false, false, false});
  const json out = ff::measure::run_metrics(f.dir.string());
  EXPECT_EQ(out["run_status"], "failed");
  EXPECT_EQ(value(out, "adhered_particles", "final"), 2);
  EXPECT_DOUBLE_EQ(value(out, "adhered_fraction", "final"), 0.5);
  EXPECT_DOUBLE_EQ(value(out, "largest_adhered_diameter", "final"), 22e-6);
  const std::string text = ff::measure::headline_text(f.c, out);
  EXPECT_NE(text.find("adhesion case " + f.c.case_id + ", yade run failed:"), std::string::npos) << text;
  EXPECT_NE(headline_line(text, "adhered_fraction@final").find(" 0.5 "), std::string::npos) << text;
  EXPECT_NE(headline_line(text, "largest_adhered_diameter@final").find(" 22 um "), std::string::npos) << text;
  EXPECT_EQ(headline_line(text, "critical_radius@final"), "") << text;  // the escape test's
  double total = 0.0;
  for (const json& s : out["series"])
    if (s["name"] == "adhered_count")
      for (const json& v : s["value"]) total += v.get<double>();
  EXPECT_EQ(total, 2.0);  // both adhering particles fall in the table's bins (pda: 5-88 um)
}

}  // namespace
