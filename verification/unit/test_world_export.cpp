// The exported world (core/io/world_export): what `fineflow case --initial-world` adds beside the
// snapshot, and the contact-coefficient table's refusal of a file it cannot write.
#include <gtest/gtest.h>

#include <stdexcept>

#include "core/io/world_export.hpp"

namespace ff::io {
namespace {

World two_species_on_a_plate() {
  World w;
  model::Material coarse, fine, plate;
  coarse.name = "coarse", fine.name = "fine", plate.name = "plate";
  fine.modulus = 2.0 * coarse.modulus;
  plate.modulus = 10.0 * coarse.modulus;
  w.species = {coarse, fine};
  w.wall_materials = {plate};
  Wall floor;
  floor.name = "floor";
  floor.type = WallType::Plane;
  floor.normal = Vec3::UnitZ();
  w.walls.push_back(floor);
  w.particles.add(0, 0, 20e-6, 5500.0, Vec3(0.0, 0.0, 20e-6), Vec3::Zero(), Vec3::Zero());
  w.particles.add(1, 1, 10e-6, 5500.0, Vec3(1e-4, 0.0, 10e-6), Vec3::Zero(), Vec3::Zero());
  return w;
}

TEST(WorldExport, HoldsTheMaterialsTheirMixturesAndTheWalls) {
  const World w = two_species_on_a_plate();
  const json out = world_json(w, model::Profile::paper);
  EXPECT_EQ(out["particles"], 2);
  ASSERT_EQ(out["species"].size(), 2u);
  EXPECT_EQ(out["species"][1]["name"], "fine");
  ASSERT_EQ(out["mixed_materials"].size(), 2u);
  ASSERT_EQ(out["mixed_materials"][0].size(), 2u);
  ASSERT_EQ(out["wall_mixed_materials"][1].size(), 1u);
  // each mixture is model::mix's, species by species and species by wall material
  EXPECT_EQ(out["mixed_materials"][0][1]["modulus"].get<double>(), model::mix(w.species[0], w.species[1]).modulus);
  EXPECT_EQ(out["wall_mixed_materials"][1][0]["modulus"].get<double>(),
            model::mix(w.species[1], w.wall_materials[0]).modulus);
  EXPECT_NE(out["mixed_materials"][0][0]["modulus"], out["mixed_materials"][1][1]["modulus"]);
  ASSERT_EQ(out["walls"].size(), 1u);
  EXPECT_EQ(out["walls"][0]["name"], "floor");
}

TEST(WorldExport, UnwritableCoefficientFileIsNamed) {
  const std::string file = "/nonexistent-folder/coefficients.csv";
  try {
    write_contact_coefficients(file, two_species_on_a_plate(), model::Profile::paper);
    FAIL() << "wrote to " << file;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ff::io
