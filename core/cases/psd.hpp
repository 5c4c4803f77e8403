#pragma once
#include <random>
#include <string>
#include <vector>

namespace ff::cases {

// A particle size distribution as a sieve table: bins [d_min, d_max) with their mass fraction;
// diameters are uniform within a bin [STUDY.md choice]. Data files: data/psd/*.csv.
// Where shipped data (data/psd/<name>.csv) is found: $FINEFLOW_DATA, else the source tree.
std::string data_dir();

struct PsdBin {
  double d_min, d_max, mass_fraction;
};

struct Psd {
  std::string name;
  std::vector<PsdBin> bins;  // mass fractions sum to 1

  // Mass-weighted median diameter (d50), interpolated within its bin by mass.
  double d50() const;
};

// Reads `d_min_um,d_max_um,mass_percent` rows ('#' lines are comments); percentages are
// normalised only if they sum to 100 within 0.5 (else an error naming the file).
Psd load_psd(const std::string& file);
Psd parse_psd(const std::string& text, const std::string& name);

// Draws diameters reproducibly: a bin with probability proportional to its number fraction
// (mass fraction / mean particle volume of the bin), then a uniform diameter in it.
class PsdSampler {
 public:
  explicit PsdSampler(const Psd& psd);
  double draw(std::mt19937_64& rng) const;

 private:
  Psd psd_;
  std::vector<double> cumulative_;  // cumulative number fraction per bin
};

// A coarse/fine mixture of total solid volume about `total_volume` with fine volume fraction
// psi = V_fine / (V_fine + V_coarse) met to within one fine particle's volume: coarse particles
// are drawn first to (1 - psi) of the total, then fines to the volume that makes psi exact,
// stopping at the draw closest to it.
struct Mixture {
  std::vector<double> diameters;
  std::vector<int> species;  // 0 coarse, 1 fine
  double coarse_volume = 0.0, fine_volume = 0.0;
  double psi() const { return fine_volume / (fine_volume + coarse_volume); }
};
Mixture mix_powders(const Psd& coarse, const Psd& fine, double psi, double total_volume,
                    std::mt19937_64& rng);

}  // namespace ff::cases
