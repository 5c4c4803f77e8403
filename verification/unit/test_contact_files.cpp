// The contact files of `fineflow run` (case key output.contacts, docs/formats.md): off by
// default and then absent; on, one line per touching pair at each stage with the engine's force,
// in vtk/<stage>_contacts.vtp and vtk/contacts.pvd; a bad value refused naming the key; the key
// in the canonical form (and the case id) only when on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/json_reader.hpp"
#include "core/io/snapshot.hpp"

namespace {

namespace fs = std::filesystem;
using ff::io::json;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fineflow_contacts_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// fineflow ARGS, its exit status; stdout to `out`, stderr to `err` (when given).
int fineflow(const std::string& args, const fs::path& out = "/dev/null", const fs::path& err = "/dev/null") {
  const std::string cmd = std::string(FINEFLOW_BINARY) + " " + args + " > " + out.string() + " 2> " + err.string();
  return WEXITSTATUS(std::system(cmd.c_str()));
}

std::string text_of(const fs::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The numbers of the VTK XML DataArray called `name` in `section` (CellData, PointData, Points)
// (the test's own reading of the ASCII form).
std::vector<double> data_array(const std::string& vtp, const std::string& name, const std::string& section = "CellData") {
  const std::string tag = "Name=\"" + name + "\"";
  const auto from = vtp.find("<" + section), to = vtp.find("</" + section + ">");
  if (from == std::string::npos || to == std::string::npos) return {};
  const auto at = vtp.find(tag, from);
  if (at == std::string::npos || at > to) return {};
  if (at == std::string::npos) return {};
  const auto begin = vtp.find('>', at) + 1, end = vtp.find("</DataArray>", begin);
  std::istringstream in(vtp.substr(begin, end - begin));
  std::vector<double> values;
  for (double v; in >> v;) values.push_back(v);
  return values;
}

// Two steel spheres (E_c 10 MPa) overlapping by 0.1 um along x at rest, gravity and vdW off,
// and one on the bed plane (a wall contact).
constexpr double kR1 = 20e-6, kR2 = 30e-6, kOverlap = 0.1e-6;
json pair_case() {
  return json::parse(R"({
    "case_type": "scene",
    "model": {"adhesion": "none"},
    "domain": {"lo": [0, 0, 0], "hi": ["400 um", "400 um", "400 um"], "periodic": [false, true, false]},
    "gravity": [0, 0, 0],
    "duration": "0.2 us", "output": {"interval": "0.1 us"},
    "particles": [{"radius": "20 um", "position": ["100 um", "200 um", "200 um"]},
                  {"radius": "30 um", "position": ["149.9 um", "200 um", "200 um"]},
                  {"radius": "20 um", "position": ["300 um", "200 um", "19.9 um"]}],
    "walls": [{"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1]}]
  })");
}

fs::path write_case(const fs::path& dir, const json& c) {
  const fs::path file = dir / "case.json";
  std::ofstream(file) << c.dump();
  return file;
}

TEST(ContactFiles, LineOfAPairCarriesTheLinearSpringForceAndJoinsTheCentres) {
  const fs::path dir = scratch("on");
  json c = pair_case();
  c["output"]["contacts"] = true;
  const fs::path out = dir / "out";
  ASSERT_EQ(fineflow("run " + write_case(dir, c).string() + " --out " + out.string()), 0);
  const json record = json::parse(std::ifstream(out / "run.json"));
  const std::vector<std::string> stages = record["stages"];
  ASSERT_GE(stages.size(), 3u);  // t0000, t0001, ..., final (in about a fifth of the contact's duration)
  EXPECT_EQ(stages.front(), "t0000");
  // the series names every stage's file at its time
  const std::string pvd = text_of(out / "vtk" / "contacts.pvd");
  for (const std::string& stage : stages) {
    EXPECT_NE(pvd.find("file=\"" + stage + "_contacts.vtp\""), std::string::npos) << pvd;
    const std::string vtp = text_of(out / "vtk" / (stage + "_contacts.vtp"));
    ASSERT_NE(vtp.find("NumberOfLines=\"1\""), std::string::npos) << stage << ": the pair only, not the wall contact";
    const ff::io::Snapshot snap = ff::io::read_snapshot((out / "snapshots" / (stage + ".csv")).string());
    const std::vector<double> points = data_array(vtp, "position", "Points");
    ASSERT_EQ(points.size(), 6u);
    const std::vector<double> ids_a = data_array(vtp, "id_a"), ids_b = data_array(vtp, "id_b");
    ASSERT_EQ(ids_a.size(), 1u);
    ASSERT_EQ(ids_b.size(), 1u);
    // the ends are the two centres the snapshot gives (9 significant digits in the file)
    for (int end = 0; end < 2; ++end) {
      const std::int64_t id = std::int64_t(end == 0 ? ids_a[0] : ids_b[0]);
      const auto p = std::find_if(snap.particles.begin(), snap.particles.end(), [&](const auto& q) { return q.id == id; });
      ASSERT_NE(p, snap.particles.end());
      const ff::Vec3 centre = p->x;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(points[3 * end + k], centre[k], 1e-12) << stage << " end " << end;
    }
    const std::vector<double> fn = data_array(vtp, "normal_force"), force = data_array(vtp, "force"),
                              normal = data_array(vtp, "normal");
    ASSERT_EQ(fn.size(), 1u);
    ASSERT_EQ(force.size(), 3u);
    ASSERT_EQ(normal.size(), 3u);
    EXPECT_NEAR(std::abs(normal[0]), 1.0, 1e-8);
    EXPECT_EQ(data_array(vtp, "normal_force", "PointData"), (std::vector<double>{fn[0], fn[0]}));  // both ends
    if (stage == "t0000") {
      // at rest: Eq. 1, 2, Fn = kn delta with kn = 2 E_c (Ra + Rb); the file's 9 digits and the
      // positions' rounding in um set the tolerance
      const double expected = 2.0 * 10e6 * (kR1 + kR2) * kOverlap;
      EXPECT_NEAR(fn[0], expected, 1e-7 * expected);
      EXPECT_NEAR(std::abs(force[0]), expected, 1e-7 * expected);
    } else {
      EXPECT_GT(fn[0], 0.0) << stage;  // still pressed, relaxing
    }
  }
  // the canonical form holds the key (on), so the case id differs from the case without it
  const json canonical = json::parse(std::ifstream(out / "case.json"));
  EXPECT_EQ(canonical["output"]["contacts"], true);
}

TEST(ContactFiles, OffByDefaultWritesNoneAndKeepsTheCaseId) {
  const fs::path dir = scratch("off");
  const fs::path out = dir / "out";
  json c = pair_case();
  ASSERT_EQ(fineflow("run " + write_case(dir, c).string() + " --out " + out.string()), 0);
  EXPECT_TRUE(fs::exists(out / "vtk" / "run.pvd"));
  for (const auto& entry : fs::directory_iterator(out / "vtk"))
    EXPECT_EQ(entry.path().filename().string().find("contacts"), std::string::npos) << entry.path();
  const json canonical = json::parse(std::ifstream(out / "case.json"));
  EXPECT_FALSE(canonical["output"].contains("contacts")) << canonical["output"];
  // absent, false and true: the first two one case, the third another
  auto id_of = [&](const json& document, const std::string& name) {
    const fs::path file = dir / (name + ".json");
    std::ofstream(file) << document.dump();
    EXPECT_EQ(fineflow("case " + file.string(), dir / (name + ".out")), 0);
    return json::parse(std::ifstream(dir / (name + ".out")))["case_id"].get<std::string>();
  };
  json off = c, on = c;
  off["output"]["contacts"] = false;
  on["output"]["contacts"] = true;
  const std::string absent_id = id_of(c, "absent");
  EXPECT_EQ(id_of(off, "false"), absent_id);
  EXPECT_NE(id_of(on, "true"), absent_id);
  // without VTK the contacts alone go to vtk/
  json only = on;
  only["output"]["vtk"] = false;
  ASSERT_EQ(fineflow("run " + write_case(dir, only).string() + " --out " + (dir / "only").string()), 0);
  EXPECT_TRUE(fs::exists(dir / "only" / "vtk" / "contacts.pvd"));
  EXPECT_FALSE(fs::exists(dir / "only" / "vtk" / "run.pvd"));
}

TEST(ContactFiles, BadValueIsRefusedNamingTheKey) {
  const fs::path dir = scratch("bad");
  for (const json& value : {json("yes"), json(1), json::object()}) {
    json c = pair_case();
    c["output"]["contacts"] = value;
    const fs::path file = write_case(dir, c);
    EXPECT_EQ(fineflow("case " + file.string(), "/dev/null", dir / "err.txt"), 2) << value;
    EXPECT_NE(text_of(dir / "err.txt").find(file.string() + ": $.output.contacts: must be true or false"),
              std::string::npos)
        << text_of(dir / "err.txt");
  }
  json c = pair_case();
  c["output"]["contact"] = true;
  const fs::path file = write_case(dir, c);
  EXPECT_EQ(fineflow("case " + file.string(), "/dev/null", dir / "err.txt"), 2);
  const std::string err = text_of(dir / "err.txt");
  EXPECT_NE(err.find("$.output.contact: unknown key (allowed here: contacts, interval, progress_seconds, vtk)"),
            std::string::npos)
      << err;
}

}  // namespace
