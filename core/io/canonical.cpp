#include "core/io/canonical.hpp"

#include <cstdint>
#include <cstdio>
#include <cstdlib>

namespace ff::io {

namespace {
// Numbers at 15 significant digits: "400 um", "0.4 mm" and 4e-4 differ in the last bit after
// unit conversion but are one case.
json rounded(const json& j) {
  if (j.is_number_float()) {
    char b[32];
    std::snprintf(b, sizeof b, "%.15g", j.get<double>());
    return std::strtod(b, nullptr);
  }
  if (j.is_array() || j.is_object()) {
    json out = j;
    for (auto it = out.begin(); it != out.end(); ++it) *it = rounded(*it);
    return out;
  }
  return j;
}
}  // namespace

std::string document_digest(const json& document) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : rounded(document).dump()) {
    h ^= ch;
    h *= 1099511628211ULL;
  }
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

}  // namespace ff::io
