#pragma once
#include <bit>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

// The contact laws are small and called from the one hot loop; GCC's inliner gives up on them
// inside the large force kernel, so they are forced inline.
#define FF_INLINE inline __attribute__((always_inline))

namespace ff {
// c ? a : b with both operands evaluated, as a bit mask (no branch to mispredict); GCC turns a
// plain ternary on expensive operands back into a branch.
FF_INLINE double select(bool c, double a, double b) {
  const std::uint64_t mask = -std::uint64_t(c);
  return std::bit_cast<double>((std::bit_cast<std::uint64_t>(a) & mask) |
                               (std::bit_cast<std::uint64_t>(b) & ~mask));
}
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
}  // namespace ff
