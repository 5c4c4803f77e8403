#pragma once
#include <string>

namespace ff::io {

// Physical dimension of a case-file quantity. A value is a number in SI units or a string
// "<number> <unit>" with a unit of that dimension; it is converted to SI once, at parsing.
enum class Dimension {
  Dimensionless, Length, Time, Velocity, AngularVelocity, Acceleration, Density, Pressure,
  Energy, Mass
};

const char* dimension_name(Dimension d);
// Units accepted for a dimension, for error messages ("m, mm, um, nm").
std::string allowed_units(Dimension d);
// Factor to SI of `unit` for dimension d; throws std::invalid_argument if unknown for d.
double unit_factor(Dimension d, const std::string& unit);
// Parses "<number> <unit>"; throws std::invalid_argument naming what is allowed. A bare number
// ("0.001") is SI unless `unit_required` (case files: a string says its unit, or it is refused,
// so that "0.001" meant as mm is never taken as metres).
double parse_quantity(const std::string& text, Dimension d, bool unit_required = false);

}  // namespace ff::io
