// Case-file validation: every class of bad input is refused with one message naming the JSON
// path and what is allowed; the canonical form (and so the case id) ignores key order and units.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/cases/scene.hpp"
#include "core/cases/case_file.hpp"
#include "verification/unit/case_errors.hpp"
#include "core/io/snapshot.hpp"

namespace ff::cases {
namespace {

json minimal_scene() {
  return json::parse(R"({
    "case_type": "scene",
    "domain": {"lo": [0, 0, 0], "hi": ["400 um", "400 um", "400 um"], "periodic": [false, true, false]},
    "duration": "0.1 ms",
    "particles": [{"radius": "20 um", "position": ["100 um", "100 um", "30 um"]},
                  {"radius": "30 um", "position": ["200 um", "100 um", "40 um"]}],
    "walls": [{"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}]
  })");
}

using testing::error_of;
using testing::expect_error;
using io::read_snapshot;
using io::Snapshot;
using io::snapshot_header;
using io::snapshot_rows;
using io::write_snapshot;

TEST(CaseFile, MinimalSceneParsesWithDefaults) {
  const CaseFile c = parse_case(minimal_scene());
  const cases::SceneCase* scene = c.as<cases::SceneCase>();
  ASSERT_TRUE(scene);
  EXPECT_EQ(scene->world.particles.size(), 2u);
  EXPECT_DOUBLE_EQ(scene->world.particles.radius[0], 20e-6);
  EXPECT_DOUBLE_EQ(scene->duration, 1e-4);
  EXPECT_DOUBLE_EQ(scene->world.species[0].z0, 0.7e-9);
  EXPECT_DOUBLE_EQ(c.canonical["materials"]["steel"]["modulus"].get<double>(), 10e6);
  EXPECT_EQ(c.case_id.size(), 16u);
}

TEST(CaseFile, CanonicalFormIgnoresKeyOrderAndUnits) {
  json a = minimal_scene();
  json b = minimal_scene();
  b["particles"][0]["radius"] = 2e-5;            // SI number instead of "20 um"
  b["domain"]["hi"] = {"0.4 mm", 4e-4, "400000 nm"};
  EXPECT_EQ(parse_case(a).case_id, parse_case(b).case_id);
  b["seed"] = 2;
  EXPECT_NE(parse_case(a).case_id, parse_case(b).case_id);
}

TEST(CaseFile, UnknownKeyNamesItsPathAndTheAllowedKeys) {
  json d = minimal_scene();
  d["particles"][1]["radios"] = 1.0;
  expect_error(d, "$.particles[1].radios", "unknown key (allowed here: ");
  d = minimal_scene();
  d["materials"] = {{"steel", {{"modulus", "10 MPa"}, {"poisson", 0.3}}}};
  expect_error(d, "$.materials.steel.poisson", "unknown key");
}

TEST(CaseFile, MissingFieldIsNamed) {
  json d = minimal_scene();
  d.erase("duration");
  expect_error(d, "$.duration", "is required");
  d = minimal_scene();
  d["particles"][0].erase("position");
  expect_error(d, "$.particles[0].position", "is required");
  d = minimal_scene();
  d.erase("case_type");
  expect_error(d, "$.case_type", "is required");
}

TEST(CaseFile, WrongTypeOrUnitIsNamed) {
  json d = minimal_scene();
  d["particles"][0]["radius"] = true;
  expect_error(d, "$.particles[0].radius", "must be a number");
  d = minimal_scene();
  d["particles"][0]["radius"] = "20 kg";
  expect_error(d, "$.particles[0].radius", "allowed: m, mm, um, nm");
  d = minimal_scene();
  d["duration"] = "3 um";
  expect_error(d, "$.duration", "not a unit of time");
  d = minimal_scene();
  d["particles"][0]["position"] = {1, 2};
  expect_error(d, "$.particles[0].position", "array of 3");
  d = minimal_scene();
  d["case_type"] = "spreding";
  expect_error(d, "$.case_type", "allowed: \"scene\"");
}

TEST(CaseFile, NonPhysicalValuesAreRefusedWithTheAllowedRange) {
  json d = minimal_scene();
  d["particles"][0]["radius"] = 0;
  expect_error(d, "$.particles[0].radius", "allowed > 0");
  d = minimal_scene();
  d["materials"] = {{"steel", {{"restitution", 1.2}}}};
  expect_error(d, "$.materials.steel.restitution", "allowed (0, 1]");
  d["materials"] = {{"steel", {{"restitution", 0.0}}}};
  expect_error(d, "$.materials.steel.restitution", "allowed (0, 1]");
  d["materials"] = {{"steel", {{"friction", -0.1}}}};
  expect_error(d, "$.materials.steel.friction", "allowed >= 0");
  d = minimal_scene();
  d["particles"][0]["position"] = {"100 um", "500 um", "30 um"};  // outside periodic y
  expect_error(d, "$.particles[0].position", "outside the periodic domain");
  d = minimal_scene();
  d["particles"][1]["position"] = {"200 um", "100 um", "450 um"};  // above the closed z range
  expect_error(d, "$.particles[1].position", "outside the non-periodic domain along axis 2");
  d["particles"][1]["position"] = {"-1 um", "100 um", "40 um"};
  expect_error(d, "$.particles[1].position", "outside the non-periodic domain along axis 0");
}

TEST(CaseFile, OverlappingParticlesAreRefusedNamingThem) {
  json d = minimal_scene();
  d["particles"][1]["position"] = {"140 um", "100 um", "30 um"};  // 10 um overlap, tolerance 0.2 um
  const CaseFile c = parse_case(d);
  try {
    cases::scene_engine(*c.as<cases::SceneCase>());
    FAIL() << "overlap accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "$.particles[0]") << e.what();
    EXPECT_NE(std::string(e.what()).find("overlaps $.particles[1] by 1e-05 m"), std::string::npos) << e.what();
  }
  d = minimal_scene();
  d["particles"][1]["position"] = {"200 um", "100 um", "20 um"};  // 10 um into the bed plane
  const CaseFile on_wall = parse_case(d);
  try {
    cases::scene_engine(*on_wall.as<cases::SceneCase>());
    FAIL() << "wall overlap accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "$.particles[1]") << e.what();
    EXPECT_NE(std::string(e.what()).find("overlaps $.walls[0]"), std::string::npos) << e.what();
  }
}

TEST(CaseFile, TimestepAboveTheBoundIsRefusedUnlessForced) {
  json d = minimal_scene();
  d["timestep"] = {{"dt", "1 ms"}};
  const CaseFile c = parse_case(d);
  try {
    const cases::SceneCase& scene = *c.as<cases::SceneCase>();
    cases::make_engine(scene.world, scene.common);
    FAIL() << "dt above the bound accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), "$.timestep.dt");
    EXPECT_NE(std::string(e.what()).find("above the stability bound"), std::string::npos) << e.what();
  }
  d["timestep"]["force"] = true;
  const CaseFile forced = parse_case(d);
  const cases::SceneCase& forced_scene = *forced.as<cases::SceneCase>();
  EXPECT_NO_THROW(cases::make_engine(forced_scene.world, forced_scene.common));
  d["timestep"] = {{"dt", "1 ns"}, {"safety", 0.1}};
  expect_error(d, "$.timestep", "either dt or safety");
  d["timestep"] = {{"safety", 1.5}};
  expect_error(d, "$.timestep.safety", "allowed (0, 1]");
}

TEST(CaseFile, UnreadableOrMalformedFileIsNamed) {
  try {
    load_case("/nonexistent/case.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
  const auto file = std::filesystem::temp_directory_path() / "fineflow_bad_case.json";
  std::ofstream(file) << "{\"case_type\": \"scene\", ";
  try {
    load_case(file.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos);
  }
}

TEST(CaseFile, QuantityStringWithoutUnitIsRefusedNamingTheUnits) {
  // "0.001" meant as mm would otherwise be read as metres
  json d = minimal_scene();
  d["particles"][0]["radius"] = "0.001";
  expect_error(d, "$.particles[0].radius", "\"0.001\" has no unit: give a number (SI) or a string with a unit of length (m, mm, um, nm)");
  d = minimal_scene();
  d["domain"]["hi"] = {"400 um", "400", "400 um"};
  expect_error(d, "$.domain.hi[1]", "has no unit");
  d = minimal_scene();
  d["duration"] = " 1e-4 ";
  expect_error(d, "$.duration", "(s, ms, us, ns)");
  d = minimal_scene();
  d["timestep"] = {{"safety", "0.2"}};
  expect_error(d, "$.timestep.safety", "is a string: a dimensionless value is a plain number");
  d["timestep"] = {{"safety", 0.2}};  // the number itself is fine
  EXPECT_EQ(error_of(d), "");
}

// Files with the given text, parsed as `fineflow case` and `fineflow run` read them.
std::string file_error(const std::string& name, const std::string& text) {
  const auto file = std::filesystem::temp_directory_path() / name;
  std::ofstream(file, std::ios::binary) << text;
  try {
    load_case(file.string());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CaseFile, DuplicateKeyIsRefusedNamingItsPath) {
  const std::string file = (std::filesystem::temp_directory_path() / "fineflow_duplicate.json").string();
  std::string text = minimal_scene().dump();
  text.insert(1, "\"duration\": \"5 ms\", ");  // a second duration, before the first
  EXPECT_EQ(file_error("fineflow_duplicate.json", text),
            file + ": $.duration: duplicate key (a JSON object holds each key once; the file gives it twice)");
  // inside an array element, and in a nested object
  json d = minimal_scene();
  text = d.dump();
  const std::string radius = "\"radius\":\"30 um\"";
  text.replace(text.find(radius), radius.size(), radius + ",\"radius\":\"31 um\"");
  EXPECT_EQ(file_error("fineflow_duplicate.json", text).rfind(file + ": $.particles[1].radius: duplicate key", 0), 0u)
      << file_error("fineflow_duplicate.json", text);
  text = R"({"case_type": "scene", "domain": {"lo": [0, 0, 0], "lo": [1, 1, 1]}})";
  EXPECT_EQ(file_error("fineflow_duplicate.json", text).rfind(file + ": $.domain.lo: duplicate key", 0), 0u);
  // the same key in two objects is no duplicate
  EXPECT_EQ(file_error("fineflow_duplicate.json", minimal_scene().dump()), "");
}

TEST(CaseFile, SyntaxErrorNamesLineAndColumn) {
  const std::string file = (std::filesystem::temp_directory_path() / "fineflow_syntax.json").string();
  const std::string message = file_error("fineflow_syntax.json", "{\n  \"case_type\": \"scene\",\n  \"seed\": 1,\n}\n");
  EXPECT_EQ(message.rfind(file + ": is not valid JSON at line 4, column 1: syntax error while parsing object key", 0), 0u)
      << message;
  const std::string unclosed = file_error("fineflow_syntax.json", "{\"case_type\": \"scene\", \"seed\": [1, 2");
  EXPECT_EQ(unclosed.rfind(file + ": is not valid JSON at line 1, column 37", 0), 0u) << unclosed;
}

TEST(CaseFile, TextThatIsNotUtf8IsRefusedWithLineAndColumn) {
  const std::string file = (std::filesystem::temp_directory_path() / "fineflow_latin1.json").string();
  // "name": "Stahl 1.4404 gegl\xfcht" written in Latin-1
  const std::string message =
      file_error("fineflow_latin1.json", "{\"case_type\": \"scene\",\n \"name\": \"gegl\xfcht\"}");
  EXPECT_EQ(message, file + ": is not valid UTF-8 at line 2, column 15 (a JSON file is UTF-8 text)");
  EXPECT_EQ(io::printable("gegl\xfcht \xc3\xbc"), "gegl\\xfcht \xc3\xbc") << "valid UTF-8 is kept";
}

TEST(CaseFile, AFailedWorldGenerationIsRefusedAtTheKeyThatDecidesIt) {
  try {
    refused_at("$.tapoff.coverage", []() -> int { throw std::runtime_error("random insertion: no free place"); });
    FAIL() << "not refused";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "$.tapoff.coverage: random insertion: no free place");
  }
}

TEST(Snapshot, RoundTripIsExactAndOrderedById) {
  const CaseFile c = parse_case(minimal_scene());
  World w = c.as<cases::SceneCase>()->world;
  w.particles.v[1] = Vec3(1.0 / 3.0, -2e-7, M_PI);
  w.time = 1.0 / 7.0;
  const auto file = (std::filesystem::temp_directory_path() / "fineflow_snapshot_test.csv").string();
  write_snapshot(file, {snapshot_header(w, "final", 12, "core"), snapshot_rows(w)});
  const Snapshot s = read_snapshot(file);
  ASSERT_EQ(s.particles.size(), 2u);
  EXPECT_EQ(s.header["stage"], "final");
  EXPECT_EQ(s.header["time"].get<double>(), w.time);
  EXPECT_EQ(s.particles[1].v, w.particles.v[1]);  // bit-exact through 17 digits
  EXPECT_EQ(s.particles[0].x, w.particles.x[0]);
  EXPECT_EQ(s.particles[1].mass, w.particles.mass[1]);
}

TEST(Snapshot, CorruptOrNewerFilesAreRefused) {
  const auto file = (std::filesystem::temp_directory_path() / "fineflow_snapshot_bad.csv").string();
  std::ofstream(file) << "# fineflow-snapshot {\"format\":\"fineflow-snapshot\",\"version\":99}\n";
  EXPECT_THROW(read_snapshot(file), InputError);
  std::ofstream(file) << "hello\n";
  EXPECT_THROW(read_snapshot(file), InputError);
  const CaseFile c = parse_case(minimal_scene());
  const World& world = c.as<cases::SceneCase>()->world;
  write_snapshot(file, {snapshot_header(world, "x", 0, "core"), snapshot_rows(world)});
  std::ofstream(file, std::ios::app) << "1,2,3\n";
  try {
    read_snapshot(file);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(":5: expected 13"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ff::cases
