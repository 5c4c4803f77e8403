// The powder case types (spreading, repose, adhesion): defaults and derived geometry follow
// docs/case_files.md and docs/study.md; bad input names its JSON path and what is allowed.
#include <gtest/gtest.h>

#include <cmath>

#include "core/cases/cases.hpp"
#include "core/cases/case_file.hpp"
#include "verification/unit/case_errors.hpp"

namespace ff::cases {
namespace {

using testing::error_of;
using testing::expect_error;

TEST(SpreadingCase, PaperScaleDefaultsAreStudyValues) {
  const CaseFile c = parse_case(json{{"case_type", "spreading"}, {"scale", "paper"}});
  ASSERT_TRUE(c.as<SpreadingCase>());
  const SpreadingCase& s = *c.as<SpreadingCase>();
  EXPECT_DOUBLE_EQ(s.pile_length, 1400e-6);
  EXPECT_DOUBLE_EQ(s.width, 1400e-6);
  EXPECT_NEAR(s.powder.d50, 89e-6, 0.5e-6);               // baseline table, docs/study.md
  EXPECT_NEAR(s.blade_gap, 3.0 * s.powder.d50, 1e-12);    // dg = 3 d50 = 267 um
  EXPECT_NEAR(s.blade_gap, 267e-6, 2e-6);
  EXPECT_DOUBLE_EQ(s.blade_speed, 0.025);
  EXPECT_DOUBLE_EQ(s.blade_thickness, 100e-6);
  EXPECT_DOUBLE_EQ(s.sampling_trailing_margin, 1400e-6);  // "1400 um behind the blade"
  EXPECT_NEAR(s.sampling_height, 2.0 * s.powder.d50, 1e-12);
  EXPECT_EQ(s.stages, 6);
  EXPECT_GT(s.blade_height, s.insertion_height);
  // insertion region holds the pile's solid volume at the insertion solid fraction
  EXPECT_NEAR(s.insertion_height * s.pile_length * s.width * s.deposition.insertion_fraction,
              0.40 * std::pow(s.pile_length, 3), 1e-18);
  EXPECT_EQ(s.powder.species.size(), 2u);
  EXPECT_EQ(s.powder.species[0].name, "coarse");
  EXPECT_EQ(s.powder.species[1].name, "fine");
}

TEST(SpreadingCase, ScalesShrinkTheDomainNotThePhysics) {
  const CaseFile paper = parse_case(json{{"case_type", "spreading"}, {"scale", "paper"}});
  const CaseFile smoke = parse_case(json{{"case_type", "spreading"}, {"scale", "smoke"}});
  EXPECT_LT(smoke.as<SpreadingCase>()->pile_length, paper.as<SpreadingCase>()->pile_length);
  EXPECT_EQ(smoke.as<SpreadingCase>()->blade_gap, paper.as<SpreadingCase>()->blade_gap);
  EXPECT_EQ(smoke.as<SpreadingCase>()->blade_speed, paper.as<SpreadingCase>()->blade_speed);
  EXPECT_EQ(smoke.as<SpreadingCase>()->powder.species[0].z0, paper.as<SpreadingCase>()->powder.species[0].z0);
  EXPECT_NE(smoke.case_id, paper.case_id);
}

// quick is a half-length, half-width slice of the paper's pile at the paper's height: the solid
// volume per unit footprint (pile_volume_factor L^3 / (L W)) is the paper's 0.40 x 1400 um, and
// so is the most a pile may hold relative to it (1.5x), whatever L and W are.
TEST(SpreadingCase, QuickIsAHalfLengthHalfWidthSliceAtThePapersHeight) {
  const SpreadingCase paper = *parse_case(json{{"case_type", "spreading"}, {"scale", "paper"}}).as<SpreadingCase>();
  const SpreadingCase quick = *parse_case(json{{"case_type", "spreading"}, {"scale", "quick"}}).as<SpreadingCase>();
  EXPECT_DOUBLE_EQ(quick.pile_length, 700e-6);
  EXPECT_DOUBLE_EQ(quick.width, 700e-6);
  const auto solid_height = [](const SpreadingCase& s) {
    return s.pile_volume_factor * std::pow(s.pile_length, 3) / (s.pile_length * s.width);
  };
  EXPECT_NEAR(solid_height(paper), 0.40 * 1400e-6, 1e-15);
  EXPECT_NEAR(solid_height(quick), solid_height(paper), 1e-15);
  EXPECT_NEAR(quick.pile_volume_factor, 0.80, 1e-12);
  EXPECT_EQ(quick.sampling_trailing_margin, paper.sampling_trailing_margin);
  // a narrower slice keeps the height too, and a pile above 1.5x the paper's height is refused
  const SpreadingCase narrow = *parse_case(json{{"case_type", "spreading"}, {"scale", "quick"},
                                                {"geometry", {{"width", "350 um"}}}}).as<SpreadingCase>();
  EXPECT_NEAR(solid_height(narrow), solid_height(paper), 1e-15);
  parse_case(json{{"case_type", "spreading"}, {"scale", "quick"}, {"geometry", {{"pile_volume_factor", 1.2}}}});
  expect_error({{"case_type", "spreading"}, {"scale", "quick"}, {"geometry", {{"pile_volume_factor", 1.21}}}},
               "$.geometry.pile_volume_factor", "allowed");
  expect_error({{"case_type", "spreading"}, {"scale", "paper"}, {"geometry", {{"pile_volume_factor", 0.61}}}},
               "$.geometry.pile_volume_factor", "allowed");
}

TEST(SpreadingCase, CanonicalFormHoldsTheTableSoTheIdFollowsItsContent) {
  const CaseFile named = parse_case(json{{"case_type", "spreading"}});
  const json inline_table = named.canonical["powders"]["coarse"]["psd"];
  ASSERT_TRUE(inline_table.contains("bins"));
  json doc = {{"case_type", "spreading"}};
  doc["powders"]["coarse"]["psd"] = inline_table;
  EXPECT_EQ(parse_case(doc).case_id, named.case_id);
  doc["powders"]["coarse"]["psd"]["bins"][0][2] = inline_table["bins"][0][2].get<double>() + 1e-3;
  doc["powders"]["coarse"]["psd"]["bins"][1][2] = inline_table["bins"][1][2].get<double>() - 1e-3;
  EXPECT_NE(parse_case(doc).case_id, named.case_id);
}

// blade.material gives the blade (and the gap closure) a material of its own; without it the
// blade takes the walls' material and the canonical form (so the id) has no such key.
TEST(SpreadingCase, BladeMaterialIsItsOwnAndAbsentFromTheCanonicalByDefault) {
  json doc = {{"case_type", "spreading"}, {"scale", "smoke"}, {"wall_material", "steel"}};
  doc["materials"] = {{"steel", json::object()}, {"slick", {{"friction", 0.0}}}};
  const CaseFile plain = parse_case(doc);
  EXPECT_FALSE(plain.canonical["blade"].contains("material"));
  doc["blade"] = {{"material", "slick"}};
  const CaseFile slick = parse_case(doc);
  EXPECT_EQ(slick.canonical["blade"]["material"], "slick");
  EXPECT_NE(slick.case_id, plain.case_id);
  const World w = initial_world(*slick.as<SpreadingCase>());
  const auto material_of = [&](const std::string& name) {
    for (const Wall& wall : w.walls)
      if (wall.name == name) return w.wall_materials.at(wall.material).friction;
    throw std::runtime_error("no wall " + name);
  };
  EXPECT_EQ(material_of("blade"), 0.0);
  EXPECT_EQ(material_of("gap_closure"), 0.0);
  EXPECT_GT(material_of("bed"), 0.0);
  EXPECT_GT(material_of("front_wall"), 0.0);
  doc["blade"] = {{"material", "gold"}};
  expect_error(doc, "$.blade.material", "unknown material \"gold\" (defined: slick, steel)");
}

// blade.edge_radius rounds the blade's edges; the gap closure reaches up into the rounding so the
// pile settles against one flat face; absent, the canonical form has no such key.
TEST(SpreadingCase, BladeEdgeRadiusRoundsTheBladeOnly) {
  json doc = {{"case_type", "spreading"}, {"scale", "smoke"}};
  const CaseFile plain = parse_case(doc);
  EXPECT_FALSE(plain.canonical["blade"].contains("edge_radius"));
  doc["blade"] = {{"edge_radius", "30 um"}};
  const CaseFile rounded = parse_case(doc);
  EXPECT_DOUBLE_EQ(rounded.canonical["blade"]["edge_radius"].get<double>(), 30e-6);
  EXPECT_NE(rounded.case_id, plain.case_id);
  const World w = initial_world(*rounded.as<SpreadingCase>());
  const auto wall = [&](const std::string& name) -> const Wall& {
    for (const Wall& x : w.walls)
      if (x.name == name) return x;
    throw std::runtime_error("no wall " + name);
  };
  EXPECT_DOUBLE_EQ(wall("blade").edge_radius, 30e-6);
  EXPECT_EQ(wall("gap_closure").edge_radius, 0.0);
  const double gap = rounded.as<SpreadingCase>()->blade_gap;
  EXPECT_NEAR(wall("gap_closure").center.z() + wall("gap_closure").half_extents.z(), gap + 30e-6, 1e-15);
  // the gap stays the blade's lowest point
  EXPECT_NEAR(wall("blade").center.z() - wall("blade").half_extents.z(), gap, 1e-15);
  doc["blade"] = {{"edge_radius", "60 um"}};  // beyond half the 100 um thickness
  expect_error(doc, "$.blade.edge_radius", "allowed");
}

TEST(SpreadingCase, BadInputNamesThePath) {
  expect_error({{"case_type", "spreading"}, {"fine_fraction", 1.0}}, "$.fine_fraction", "allowed");
  expect_error({{"case_type", "spreading"}, {"fine_fraction", -0.1}}, "$.fine_fraction", "allowed");
  expect_error({{"case_type", "spreading"}, {"scale", "huge"}}, "$.scale", "\"smoke\"");
  expect_error({{"case_type", "spreading"}, {"blade", {{"speed", 0}}}}, "$.blade.speed", "allowed");
  expect_error({{"case_type", "spreading"}, {"blade", {{"height", "100 um"}}}}, "$.blade.height", "overtops");
  expect_error({{"case_type", "spreading"}, {"blade", {{"colour", "red"}}}}, "$.blade.colour", "unknown key");
  expect_error({{"case_type", "spreading"}, {"geometry", {{"width", "200 um"}}}}, "$.geometry.width",
               "twice the largest diameter");
  expect_error({{"case_type", "spreading"}, {"powders", {{"coarse", {{"psd", "nonexistent"}}}}}},
               "$.powders.coarse.psd", "cannot open");
  expect_error({{"case_type", "spreading"}, {"powders", {{"fine", {{"material", "gold"}}}}}},
               "$.powders.fine.material", "unknown material");
  expect_error({{"case_type", "spreading"}, {"deposition", {{"insertion_fraction", 0.5}}}},
               "$.deposition.insertion_fraction", "allowed");
  expect_error({{"case_type", "spreading"}, {"deposition", {{"min_time", "1 s"}, {"max_time", "0.5 s"}}}},
               "$.deposition.max_time", "min_time");
  expect_error({{"case_type", "spreading"}, {"spreading", {{"stages", 6}, {"max_travel", "10 um"}}}},
               "$.spreading.max_travel", "last stage");
  json bad_bins = {{"case_type", "spreading"}};
  bad_bins["powders"]["coarse"]["psd"] = {{"name", "x"}, {"bins", {{50e-6, 60e-6, 0.5}}}};
  expect_error(bad_bins, "$.powders.coarse.psd.bins", "sum to");
}

TEST(ReposeCase, PaperDefaultsAndBadInput) {
  const CaseFile c = parse_case(json{{"case_type", "repose"}, {"scale", "paper"}});
  ASSERT_TRUE(c.as<ReposeCase>());
  EXPECT_DOUBLE_EQ(c.as<ReposeCase>()->cylinder_radius, 800e-6);
  EXPECT_EQ(c.as<ReposeCase>()->particle_count, 9716);  // paper Figure 5
  EXPECT_DOUBLE_EQ(c.as<ReposeCase>()->lift_speed, 0.01);
  EXPECT_NEAR(c.as<ReposeCase>()->bin_width, c.as<ReposeCase>()->powder.d50, 1e-15);
  expect_error({{"case_type", "repose"}, {"cylinder", {{"radius", "100 um"}}}}, "$.cylinder.radius", "twice");
  expect_error({{"case_type", "repose"}, {"angle", {{"fit_low", 0.9}, {"fit_high", 0.1}}}}, "$.angle.fit_high",
               "fit_low");
}

TEST(AdhesionCase, EscapeRunsWithoutGravityAndTapoffWithIt) {
  const CaseFile e = parse_case(json{{"case_type", "adhesion"}, {"mode", "escape"}});
  EXPECT_EQ(e.as<AdhesionCase>()->powder.gravity.norm(), 0.0);
  EXPECT_EQ(e.as<AdhesionCase>()->escape_radii.size(), 12u);
  const CaseFile t = parse_case(json{{"case_type", "adhesion"}, {"mode", "tapoff"}});
  EXPECT_DOUBLE_EQ(t.as<AdhesionCase>()->powder.gravity.z(), -9.81);
  EXPECT_DOUBLE_EQ(t.as<AdhesionCase>()->tap_speed, 7e-3);
  EXPECT_EQ(t.as<AdhesionCase>()->powder.coarse.name, "pda");
  expect_error({{"case_type", "adhesion"}, {"mode", "tapoff"}, {"fine_fraction", 0.1}}, "$.fine_fraction",
               "must be 0");
  expect_error({{"case_type", "adhesion"}, {"escape", {{"radii", {"10 um"}}}}}, "$.escape.radii", "at least 2");
  expect_error({{"case_type", "adhesion"}, {"mode", "glue"}}, "$.mode", "\"escape\"");
}

TEST(PowderCases, InitialWorldsAreOverlapFreeAndInsideTheirContainers) {
  const CaseFile s = parse_case(json{{"case_type", "spreading"}, {"scale", "smoke"}, {"fine_fraction", 0.04}});
  const World w = cases::initial_world(s);
  const Particles& p = w.particles;
  ASSERT_GT(p.size(), 20u);
  double fine_volume = 0.0, volume = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = 4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3);
    volume += v;
    if (p.species[i] == 1) fine_volume += v;
    EXPECT_GE(p.x[i].x() - p.radius[i], 0.0);
    EXPECT_LE(p.x[i].x() + p.radius[i], s.as<SpreadingCase>()->pile_length);
    EXPECT_GE(p.x[i].z() - p.radius[i], 0.0);
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GE(w.box.minimum_image(p.x[j] - p.x[i]).norm(), p.radius[i] + p.radius[j]);
  }
  // Psi met within one fine particle's volume (20-40 um: at most (4/3) pi (20 um)^3)
  EXPECT_NEAR(fine_volume / volume, 0.04, 4.0 / 3.0 * M_PI * std::pow(20e-6, 3) / volume);

  const CaseFile r = parse_case(json{{"case_type", "repose"}, {"scale", "smoke"}});
  const World wr = cases::initial_world(r);
  EXPECT_EQ(wr.particles.size(), 150u);
  for (std::size_t i = 0; i < wr.particles.size(); ++i)
    EXPECT_LE(std::hypot(wr.particles.x[i].x(), wr.particles.x[i].y()) + wr.particles.radius[i],
              r.as<ReposeCase>()->cylinder_radius * (1 + 1e-12));

  const CaseFile t = parse_case(json{{"case_type", "adhesion"}, {"mode", "tapoff"}, {"scale", "smoke"}});
  const World wt = cases::initial_world(t);
  for (std::size_t i = 0; i < wt.particles.size(); ++i)
    EXPECT_DOUBLE_EQ(wt.particles.x[i].z(), wt.particles.radius[i]) << "on the plate at zero gap";
}

// `fineflow case` reports these budgets (particle-steps) so a cluster job can size its time:
// each phase's step count is its longest duration over dt, rounded up.
TEST(PlannedSteps, EachPhaseIsItsLongestDurationOverDt) {
  const double dt = 1e-7;
  const CaseFile s = parse_case(json{{"case_type", "spreading"}, {"scale", "smoke"},
                                     {"deposition", {{"max_time", "5 ms"}}},
                                     {"spreading", {{"max_travel", "100 um"}, {"stages", 2}, {"stage_spacing", "50 um"}}}});
  const World ws = cases::initial_world(s);
  const cases::PlannedSteps ps = cases::planned_steps(s, ws, dt);
  ASSERT_EQ(ps.phases.size(), 2u);
  EXPECT_EQ(ps.phases[0], (std::pair<std::string, std::int64_t>{"deposition", 50000}));  // 5 ms / 0.1 us
  EXPECT_EQ(ps.phases[1], (std::pair<std::string, std::int64_t>{"spreading", 40000}));   // 100 um at 25 mm/s = 4 ms
  EXPECT_EQ(ps.total(), 90000);
  EXPECT_DOUBLE_EQ(ps.particle_steps, 90000.0 * double(ws.particles.size()));

  const CaseFile f = parse_case(json{{"case_type", "spreading"}, {"scale", "smoke"},
                                     {"deposition", {{"max_time", "5 ms"}}}, {"spreading", {{"stop_after_deposition", true}}}});
  EXPECT_EQ(cases::planned_steps(f, cases::initial_world(f), dt).total(), 50000) << "the force-ratio case only deposits";

  const CaseFile r = parse_case(json{{"case_type", "repose"}, {"scale", "smoke"}, {"deposition", {{"max_time", "2.5 ms"}}}});
  const cases::PlannedSteps pr = cases::planned_steps(r, cases::initial_world(r), dt);
  ASSERT_EQ(pr.phases.size(), 3u);
  EXPECT_EQ(pr.phases[0].second, 25000);
  EXPECT_EQ(pr.phases[2].second, 25000);
  // the lift clears at most the insertion height plus d_max, at 10 mm/s
  EXPECT_EQ(pr.phases[1].second,
            std::int64_t(std::ceil((r.as<ReposeCase>()->insertion_height + r.as<ReposeCase>()->powder.d_max) / 0.01 / dt - 1e-9)));
  EXPECT_DOUBLE_EQ(pr.particle_steps, double(pr.total()) * 150.0);

  const CaseFile t = parse_case(json{{"case_type", "adhesion"}, {"mode", "tapoff"}, {"scale", "smoke"},
                                     {"deposition", {{"max_time", "3 ms"}}}});
  const World wt = cases::initial_world(t);
  const cases::PlannedSteps pt = cases::planned_steps(t, wt, dt);
  EXPECT_EQ(pt.total(), 30000 + 20000);  // the layer's 3 ms, the tap's 2 ms (default tap_time)
  EXPECT_DOUBLE_EQ(pt.particle_steps, 50000.0 * double(wt.particles.size()));

  // escape: round 0 moves the 12 listed radii, each of the 2 refinement rounds 12 new ones
  const CaseFile e = parse_case(json{{"case_type", "adhesion"}, {"mode", "escape"}, {"scale", "smoke"},
                                     {"escape", {{"time", "1 ms"}}}});
  const cases::PlannedSteps pe = cases::planned_steps(e, cases::initial_world(e), dt);
  ASSERT_EQ(pe.phases.size(), 3u);
  EXPECT_EQ(pe.total(), 30000);
  EXPECT_DOUBLE_EQ(pe.particle_steps, 30000.0 * 12.0);
}

// Each case type answers for itself (case_file.hpp's CaseSpec): the spec it parses to, whether
// it checkpoints, the stages `fineflow metrics` measures (those its runner writes) and its powder.
TEST(CaseTypes, EachTypeGivesItsSpecStagesCheckpointsAndPowder) {
  const CaseFile spreading = parse_case(json{{"case_type", "spreading"}, {"scale", "smoke"}, {"spreading", {{"stages", 2}}}});
  ASSERT_TRUE(spreading.as<SpreadingCase>());
  EXPECT_FALSE(spreading.as<ReposeCase>());
  EXPECT_EQ(spreading.case_type, SpreadingCase::kType);
  EXPECT_EQ(*measured_stages(spreading), (std::vector<std::string>{"deposited", "blade_1", "blade_2", "final"}));
  EXPECT_TRUE(supports_checkpoints(spreading));
  EXPECT_EQ(powder(spreading), &spreading.as<SpreadingCase>()->powder);

  const CaseFile deposit = parse_case(json{{"case_type", "spreading"}, {"scale", "smoke"},
                                           {"spreading", {{"stop_after_deposition", true}}}});
  EXPECT_EQ(*measured_stages(deposit), (std::vector<std::string>{"deposited"}));

  const CaseFile repose = parse_case(json{{"case_type", "repose"}, {"scale", "smoke"}});
  ASSERT_TRUE(repose.as<ReposeCase>());
  EXPECT_EQ(*measured_stages(repose), (std::vector<std::string>{"final"}));
  EXPECT_TRUE(supports_checkpoints(repose));
  EXPECT_EQ(powder(repose), &repose.as<ReposeCase>()->powder);

  const CaseFile escape = parse_case(json{{"case_type", "adhesion"}, {"mode", "escape"}, {"escape", {{"refine_rounds", 1}}}});
  ASSERT_TRUE(escape.as<AdhesionCase>());
  EXPECT_EQ(*measured_stages(escape), (std::vector<std::string>{"round_0", "round_1", "final"}));
  EXPECT_FALSE(supports_checkpoints(escape)) << "rounds of milliseconds run again from the start";
  const CaseFile tapoff = parse_case(json{{"case_type", "adhesion"}, {"mode", "tapoff"}, {"scale", "smoke"}});
  EXPECT_EQ(*measured_stages(tapoff), (std::vector<std::string>{"final"}));
  EXPECT_TRUE(supports_checkpoints(tapoff));

  const CaseFile scene = parse_case(json{{"case_type", "scene"},
                                         {"domain", {{"lo", {0, 0, 0}}, {"hi", {"1 mm", "1 mm", "1 mm"}}}},
                                         {"duration", "0.1 ms"},
                                         {"particles", json::array({{{"radius", "20 um"}, {"position", {"0.5 mm", "0.5 mm", "0.5 mm"}}}})}});
  ASSERT_TRUE(scene.as<SceneCase>());
  EXPECT_FALSE(measured_stages(scene)) << "a scene's stages are the snapshots it wrote";
  EXPECT_FALSE(supports_checkpoints(scene));
  EXPECT_EQ(powder(scene), nullptr);

  // the allowed case types are the variant's, in its order
  expect_error(json{{"case_type", "heap"}}, "$.case_type", "allowed: \"scene\", \"spreading\", \"repose\", \"adhesion\"");
}

}  // namespace
}  // namespace ff::cases
