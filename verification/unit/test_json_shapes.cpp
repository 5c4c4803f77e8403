// The shared JSON shapes (core/io/json_shapes): each shape written and read back exactly, in every
// form a format uses, and bad input refused with an error naming the JSON path.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/io/json_shapes.hpp"

namespace ff::io {
namespace {

// The error message of `f`, or "" if it succeeded.
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::string& message, const std::string& path, const std::string& words) {
  ASSERT_FALSE(message.empty()) << "accepted bad input, expected an error at " << path;
  EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
  EXPECT_NE(message.find(words), std::string::npos) << message;
}

TEST(JsonShapes, VectorRoundTrip) {
  const Vec3 v(1.0 / 3.0, -0.0, 6.02e23);
  const json j = json::parse(vec3_json(v).dump());  // through text, as the files hold it
  const Vec3 back = read_vec3(j, "$.v");
  EXPECT_EQ(back, v);
  EXPECT_TRUE(std::signbit(back[1]));  // -0.0 kept
  EXPECT_EQ(read_vec3_list(json::array({vec3_json(v), vec3_json(-v)}), "$.x")[1], -v);
}

TEST(JsonShapes, VectorOfLengthTwoNamesThePath) {
  expect_error(error_of([] { read_vec3(json::array({1.0, 2.0}), "snap.csv header.box.lo"); }),
               "snap.csv header.box.lo", "must be an array of 3 numbers");
  expect_error(error_of([] { read_vec3_list(json::array({json::array({1, 2, 3}), json::array({1, 2})}), "$.particles.x"); }),
               "$.particles.x[1]", "array of 3 numbers");
  // plain SI only where fineflow wrote the file; a case file takes units
  json canon;
  const json snapshot = {{"lo", {"1 mm", 0, 0}}};
  ObjectReader si(snapshot, "snap.csv header.box", canon, Units::si_only);
  expect_error(error_of([&] { si.vector("lo", Dimension::Length); }), "snap.csv header.box.lo", "array of 3 numbers");
  ObjectReader case_file(snapshot, "$.domain", canon);
  EXPECT_EQ(case_file.vector("lo", Dimension::Length), Vec3(1e-3, 0, 0));
  const json two = {{"lo", {"1 mm", 0}}};
  ObjectReader short_case(two, "$.domain", canon);
  expect_error(error_of([&] { short_case.vector("lo", Dimension::Length); }), "$.domain.lo", "array of 3 values");
}

TEST(JsonShapes, MaterialRoundTrip) {
  model::Material m;
  m.name = "glass";
  m.density = 2500.0;
  m.modulus = 1.0 / 3.0 * 1e7;
  m.restitution = 0.45;
  m.stiffness_ratio = 2.5;
  m.friction = 0.3;
  m.rolling_friction = 0.1;
  m.hamaker = 6.5e-20;
  m.z0 = 0.4e-9;
  json j = json::parse(material_json(m).dump());
  EXPECT_EQ(j.at("name"), "glass");
  j.erase("name");  // a case file names a material by its key
  json canon;
  ObjectReader r(j, "$.materials.glass", canon);
  const model::Material back = read_material(r, "glass");
  EXPECT_EQ(material_json(back), material_json(m));
  // the canonical form holds the same numbers
  EXPECT_EQ(canon, j);
}

TEST(JsonShapes, MaterialErrorsNameThePath) {
  json canon;
  const json bad = {{"restitution", 1.5}};
  ObjectReader r(bad, "$.materials.steel", canon);
  expect_error(error_of([&] { read_material(r, "steel"); }), "$.materials.steel.restitution", "allowed (0, 1]");
}

Wall sample_wall(WallType type) {
  Wall w;
  w.name = std::string("side");  // (a literal assignment here trips a false -Wrestrict of GCC 12)
  w.type = type;
  w.point = Vec3(1e-4, -0.0, 2e-4);
  w.normal = Vec3(0.6, 0.0, 0.8);
  w.center = Vec3(-1e-4, 3e-4, 1.0 / 3.0 * 1e-3);
  w.half_extents = Vec3(5e-5, 4e-4, 3e-4);
  w.radius = 3.3e-4;
  w.height = 8e-4;
  w.material = 2;
  w.adhesion = false;
  w.active = false;
  w.motion.velocity = Vec3(0.025, 0.0, -1e-3);
  w.motion.start = 1e-5;
  w.motion.end = 2.5e-4;
  return w;
}

// every field a form carries, compared exactly
void expect_same_geometry(const Wall& a, const Wall& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.type, b.type);
  switch (a.type) {
    case WallType::Plane:
      EXPECT_EQ(a.point, b.point);
      EXPECT_EQ(a.normal, b.normal);
      break;
    case WallType::Box:
      EXPECT_EQ(a.center, b.center);
      EXPECT_EQ(a.half_extents, b.half_extents);
      EXPECT_EQ(a.edge_radius, b.edge_radius);
      break;
    case WallType::Cylinder:
      EXPECT_EQ(a.center, b.center);
      EXPECT_EQ(a.radius, b.radius);
      EXPECT_EQ(a.height, b.height);
      break;
  }
}

void expect_same_motion(const WallMotion& a, const WallMotion& b) {
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.end, b.end);
}

Wall read_back(const json& written, WallForm form, Wall w = {}) {
  const json j = json::parse(written.dump());
  json scratch;
  ObjectReader r(j, "$.walls[0]", scratch, Units::si_only);
  read_wall(r, form, w);
  return w;
}

TEST(JsonShapes, WallRoundTripInEveryStoredForm) {
  for (WallType type : {WallType::Plane, WallType::Box, WallType::Cylinder}) {
    const Wall w = sample_wall(type);
    // World: everything, at t = 0, never-stopping motion as null
    Wall world = read_back(wall_json(w, WallForm::World), WallForm::World);
    expect_same_geometry(world, w);
    EXPECT_EQ(world.material, w.material);
    EXPECT_EQ(world.adhesion, w.adhesion);
    EXPECT_EQ(world.active, w.active);
    expect_same_motion(world.motion, w.motion);
    Wall forever = w;
    forever.motion.end = std::numeric_limits<double>::infinity();
    EXPECT_TRUE(wall_json(forever, WallForm::World)["motion"]["end"].is_null());
    expect_same_motion(read_back(wall_json(forever, WallForm::World), WallForm::World).motion, forever.motion);

    // Snapshot: the pose at the snapshot's time, read back at rest
    const double t = 1.5e-4;
    const Wall snap = read_back(wall_json(w, WallForm::Snapshot, t), WallForm::Snapshot);
    Wall moved = w;
    moved.point = w.point + w.motion.displacement(t);
    moved.center = w.center + w.motion.displacement(t);
    expect_same_geometry(snap, moved);
    EXPECT_EQ(snap.active, w.active);
    expect_same_motion(snap.motion, WallMotion{});
    EXPECT_EQ(wall_json(w, WallForm::Snapshot, t).at("velocity"), vec3_json(w.motion.velocity));

    // State: the dynamic part onto the case's wall of that name
    Wall other = w;
    other.active = true;
    other.motion = {};
    const Wall state = read_back(wall_json(w, WallForm::State), WallForm::State, other);
    EXPECT_EQ(state.active, w.active);
    expect_same_motion(state.motion, w.motion);
    expect_same_motion(read_back(wall_json(forever, WallForm::State), WallForm::State, other).motion, forever.motion);
  }
}

// A box's rounded edges travel in every form; square edges write no key (the forms written before
// the key existed read back alike), and a radius beyond the smallest half extent is refused.
TEST(JsonShapes, BoxEdgeRadiusOnlyWhenRounded) {
  Wall w = sample_wall(WallType::Box);
  EXPECT_FALSE(wall_json(w, WallForm::World).contains("edge_radius"));
  w.edge_radius = 2e-5;
  for (WallForm form : {WallForm::World, WallForm::Snapshot})
    EXPECT_EQ(read_back(wall_json(w, form), form).edge_radius, 2e-5);
  json too_round = wall_json(w, WallForm::World);
  too_round["edge_radius"] = 6e-5;  // the smallest half extent is 5e-5
  json scratch;
  ObjectReader r(too_round, "$.walls[0]", scratch, Units::si_only);
  Wall back;
  expect_error(error_of([&] { read_wall(r, WallForm::World, back); }), "$.walls[0].edge_radius", "allowed");
}

TEST(JsonShapes, CaseFileWallTakesUnitsAndDefaults) {
  const json j = {{"type", "cylinder"}, {"center", {"300 um", "300 um", 0}}, {"radius", "330 um"}, {"height", "0.8 mm"},
                  {"motion", {{"velocity", {0, 0, "1 mm/s"}}}}};
  json canon;
  ObjectReader r(j, "$.walls[3]", canon);
  const std::map<std::string, int> materials = {{"steel", 0}};
  Wall w;
  read_wall(r, WallForm::CaseFile, w, {3, &materials});
  EXPECT_EQ(w.name, "wall3");
  EXPECT_EQ(w.radius, 330e-6);
  EXPECT_FALSE(w.adhesion);  // a cylinder's default
  EXPECT_EQ(w.motion.velocity, Vec3(0, 0, 1e-3));
  EXPECT_TRUE(std::isinf(w.motion.end));
  EXPECT_EQ(canon["motion"]["end"], -1.0);  // the case file's "never stops"
  EXPECT_EQ(canon["material"], "steel");
}

TEST(JsonShapes, WallWithAMissingFieldNamesThePath) {
  json scratch;
  // a snapshot wall without its normal
  const json plane = {{"name", "floor"}, {"type", "plane"}, {"point", {0, 0, 0}}, {"active", true}};
  ObjectReader r(plane, "final.csv header.walls[0]", scratch, Units::si_only);
  Wall w;
  expect_error(error_of([&] { read_wall(r, WallForm::Snapshot, w); }), "final.csv header.walls[0].normal",
               "is required (an array of 3 numbers)");
  // a checkpoint wall without its motion's end
  json state = wall_json(sample_wall(WallType::Plane), WallForm::State);
  state.erase("end");
  ObjectReader s(state, "checkpoint.json: $.walls[1]", scratch, Units::si_only);
  Wall target = sample_wall(WallType::Plane);
  expect_error(error_of([&] { read_wall(s, WallForm::State, target); }), "checkpoint.json: $.walls[1].end",
               "null for a motion that never stops");
  // a checkpoint of another wall
  json renamed = wall_json(sample_wall(WallType::Plane), WallForm::State);
  renamed["name"] = "blade";
  ObjectReader n(renamed, "checkpoint.json: $.walls[1]", scratch, Units::si_only);
  expect_error(error_of([&] { read_wall(n, WallForm::State, target); }), "checkpoint.json: $.walls[1].name",
               "the case's wall here is side");
  // an unknown type, with the wall's name and what is allowed
  const json odd = {{"name", "cone"}, {"type", "cone"}};
  ObjectReader o(odd, "final.csv header.walls[2]", scratch, Units::si_only);
  expect_error(error_of([&] { read_wall(o, WallForm::Snapshot, w); }), "final.csv header.walls[2].type",
               "is \"cone\" (wall \"cone\"), allowed: \"plane\", \"box\", \"cylinder\"");
  // plain numbers only in the files fineflow writes
  const json with_unit = {{"name", "floor"}, {"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 1}},
                          {"active", true}, {"velocity", {0, 0, 0}}, {"start", "1 ms"}, {"end", nullptr}};
  ObjectReader u(with_unit, "checkpoint.json: $.walls[0]", scratch, Units::si_only);
  Wall floor = sample_wall(WallType::Plane);
  floor.name = "floor";
  expect_error(error_of([&] { read_wall(u, WallForm::State, floor); }), "checkpoint.json: $.walls[0].start",
               "must be a number (SI");
}

}  // namespace
}  // namespace ff::io
