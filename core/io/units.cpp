#include "core/io/units.hpp"

#include <cstdlib>
#include <stdexcept>
#include <utility>
#include <vector>

namespace ff::io {

namespace {
using Table = std::vector<std::pair<const char*, double>>;

const Table& table(Dimension d) {
  static const Table none{};
  static const Table length{{"m", 1.0}, {"mm", 1e-3}, {"um", 1e-6}, {"nm", 1e-9}};
  static const Table time{{"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}, {"ns", 1e-9}};
  static const Table velocity{{"m/s", 1.0}, {"mm/s", 1e-3}, {"um/s", 1e-6}};
  static const Table angular{{"rad/s", 1.0}};
  static const Table acceleration{{"m/s^2", 1.0}};
  static const Table density{{"kg/m^3", 1.0}, {"g/cm^3", 1e3}};
  static const Table pressure{{"Pa", 1.0}, {"kPa", 1e3}, {"MPa", 1e6}, {"GPa", 1e9}};
  static const Table energy{{"J", 1.0}, {"zJ", 1e-21}, {"aJ", 1e-18}};
  static const Table mass{{"kg", 1.0}, {"g", 1e-3}};
  switch (d) {
    case Dimension::Dimensionless: return none;
    case Dimension::Length: return length;
    case Dimension::Time: return time;
    case Dimension::Velocity: return velocity;
    case Dimension::AngularVelocity: return angular;
    case Dimension::Acceleration: return acceleration;
    case Dimension::Density: return density;
    case Dimension::Pressure: return pressure;
    case Dimension::Energy: return energy;
    case Dimension::Mass: return mass;
  }
  return none;
}
}  // namespace

const char* dimension_name(Dimension d) {
  switch (d) {
    case Dimension::Dimensionless: return "dimensionless";
    case Dimension::Length: return "length";
    case Dimension::Time: return "time";
    case Dimension::Velocity: return "velocity";
    case Dimension::AngularVelocity: return "angular velocity";
    case Dimension::Acceleration: return "acceleration";
    case Dimension::Density: return "density";
    case Dimension::Pressure: return "pressure";
    case Dimension::Energy: return "energy";
    case Dimension::Mass: return "mass";
  }
  return "?";
}

std::string allowed_units(Dimension d) {
  std::string s;
  for (const auto& [name, factor] : table(d)) s += (s.empty() ? "" : ", ") + std::string(name);
  return s.empty() ? "none (a plain number)" : s;
}

double unit_factor(Dimension d, const std::string& unit) {
  for (const auto& [name, factor] : table(d))
    if (unit == name) return factor;
  throw std::invalid_argument("unit '" + unit + "' is not a unit of " + dimension_name(d) +
                              " (allowed: " + allowed_units(d) + ")");
}

double parse_quantity(const std::string& text, Dimension d, bool unit_required) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  if (end == begin)
    throw std::invalid_argument("'" + text + "' is not a number with a unit (e.g. \"20 um\")");
  std::string unit(end);
  const auto first = unit.find_first_not_of(' ');
  unit = first == std::string::npos ? "" : unit.substr(first);
  while (!unit.empty() && unit.back() == ' ') unit.pop_back();
  if (unit.empty()) {
    if (!unit_required) return value;
    if (d == Dimension::Dimensionless)
      throw std::invalid_argument("\"" + text + "\" is a string: a dimensionless value is a plain number (e.g. " +
                                  text + ")");
    throw std::invalid_argument("\"" + text + "\" has no unit: give a number (SI) or a string with a unit of " +
                                dimension_name(d) + " (" + allowed_units(d) + ")");
  }
  return value * unit_factor(d, unit);
}

}  // namespace ff::io
