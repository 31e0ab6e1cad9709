// 2D vectors for the engine. Eigen's fixed-size Vector2d: value type, no heap, inlined arithmetic.
#pragma once
#include <Eigen/Core>
#include <limits>

namespace impulse {

using Vec2 = Eigen::Vector2d;

inline constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace impulse
