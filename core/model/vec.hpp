#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>

// The contact laws are small and called from the one hot loop; GCC's inliner gives up on them
// inside the large force kernel, so they are forced inline.
#define FF_INLINE inline __attribute__((always_inline))

namespace ff {
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
}  // namespace ff
