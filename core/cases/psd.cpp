#include "core/cases/psd.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace ff::cases {

namespace {
double sphere_volume(double d) { return std::numbers::pi / 6.0 * d * d * d; }

// Mean d^3 of a diameter uniform in [a, b].
double mean_cube(double a, double b) {
  return b > a ? (b * b * b * b - a * a * a * a) / (4.0 * (b - a)) : a * a * a;
}
}  // namespace

std::string data_dir() {
  if (const char* env = std::getenv("FINEFLOW_DATA")) return env;
  return FINEFLOW_DATA_DIR;
}

double Psd::d50() const {
  // bins in increasing diameter, mass accumulated up to one half
  std::vector<PsdBin> sorted = bins;
  std::sort(sorted.begin(), sorted.end(), [](auto& x, auto& y) { return x.d_min < y.d_min; });
  double mass = 0.0;
  for (const auto& b : sorted) {
    if (mass + b.mass_fraction >= 0.5) {
      // mass within a bin of uniform diameter grows as d^4
      const double f = (0.5 - mass) / b.mass_fraction;
      const double a4 = std::pow(b.d_min, 4), b4 = std::pow(b.d_max, 4);
      return std::pow(a4 + f * (b4 - a4), 0.25);
    }
    mass += b.mass_fraction;
  }
  return sorted.back().d_max;
}

Psd parse_psd(const std::string& text, const std::string& name) {
  Psd psd;
  psd.name = name;
  std::istringstream in(text);
  std::string line;
  bool header = false;
  int row = 0;
  double total = 0.0;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      if (line != "d_min_um,d_max_um,mass_percent")
        throw std::invalid_argument(name + ":" + std::to_string(row) + ": the header must be d_min_um,d_max_um,mass_percent");
      header = true;
      continue;
    }
    double a = 0, b = 0, w = 0;
    char c1 = 0, c2 = 0;
    std::istringstream fields(line);
    if (!(fields >> a >> c1 >> b >> c2 >> w) || c1 != ',' || c2 != ',')
      throw std::invalid_argument(name + ":" + std::to_string(row) + ": expected d_min_um,d_max_um,mass_percent");
    if (!(a > 0.0 && b >= a) || w < 0.0)
      throw std::invalid_argument(name + ":" + std::to_string(row) + ": need 0 < d_min <= d_max and mass_percent >= 0");
    total += w;
    if (w > 0.0) psd.bins.push_back({a * 1e-6, b * 1e-6, w});
  }
  if (psd.bins.empty()) throw std::invalid_argument(name + ": no bins with mass");
  if (std::abs(total - 100.0) > 0.5)
    throw std::invalid_argument(name + ": mass percentages sum to " + std::to_string(total) + ", not 100");
  for (auto& bin : psd.bins) bin.mass_fraction /= total;
  return psd;
}

Psd load_psd(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file + ": cannot open the size distribution");
  std::stringstream text;
  text << in.rdbuf();
  return parse_psd(text.str(), file);
}

PsdSampler::PsdSampler(const Psd& psd) : psd_(psd) {
  double sum = 0.0;
  for (const auto& b : psd_.bins) {
    sum += b.mass_fraction / mean_cube(b.d_min, b.d_max);
    cumulative_.push_back(sum);
  }
  for (double& c : cumulative_) c /= sum;
  cumulative_.back() = 1.0;
}

double PsdSampler::draw(std::mt19937_64& rng) const {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double u = unit(rng);
  std::size_t k = 0;
  while (k + 1 < cumulative_.size() && u >= cumulative_[k]) ++k;
  const PsdBin& b = psd_.bins[k];
  return b.d_min + (b.d_max - b.d_min) * unit(rng);
}

Mixture mix_powders(const Psd& coarse, const Psd& fine, double psi, double total_volume,
                    std::mt19937_64& rng) {
  if (!(psi >= 0.0 && psi < 1.0)) throw std::invalid_argument("fine fraction psi must be in [0, 1)");
  Mixture m;
  const PsdSampler coarse_sampler(coarse), fine_sampler(fine);
  while (m.coarse_volume < (1.0 - psi) * total_volume) {
    const double d = coarse_sampler.draw(rng);
    m.diameters.push_back(d);
    m.species.push_back(0);
    m.coarse_volume += sphere_volume(d);
  }
  const double fine_target = psi / (1.0 - psi) * m.coarse_volume;
  while (psi > 0.0) {
    const double d = fine_sampler.draw(rng);
    const double v = sphere_volume(d);
    // stop at the draw that lands closest to the target
    if (m.fine_volume + v - fine_target > fine_target - m.fine_volume) break;
    m.diameters.push_back(d);
    m.species.push_back(1);
    m.fine_volume += v;
  }
  return m;
}

}  // namespace ff::cases
