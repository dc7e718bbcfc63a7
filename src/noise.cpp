#include <cager/errors.hpp>
#include <cager/noise.hpp>

#include <cmath>
#include <random>
#include <string>

namespace cager {

Sequence add_noise(const Sequence& sequence, double sigma_fraction, unsigned seed,
                   Index reference_frame) {
  if (!(sigma_fraction >= 0.0) || !std::isfinite(sigma_fraction))
    throw InvalidInputError("add_noise: sigma must be a finite number >= 0");
  const Index n = sequence.points(), T = sequence.frames();
  if (T > 0 && (reference_frame < 0 || reference_frame >= T))
    throw InvalidInputError("add_noise: reference frame " + std::to_string(reference_frame) +
                            " out of range [0, " + std::to_string(T) + ")");
  Sequence noisy = sequence;
  if (sigma_fraction == 0.0 || n == 0 || T == 0) return noisy;
  const double radius = sigma_fraction * bounding_box_diagonal(sequence.frame(reference_frame));
  // std::uniform_real_distribution's output is implementation defined; the
  // top 53 bits of the engine's output are not.
  std::mt19937_64 rng(seed);
  auto uniform = [&rng] { return 2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0; };
  for (Index t = 0; t < T; ++t)
    for (Index i = 0; i < n; ++i) {
      // Rejection from the cube: uniform in the unit ball (accepts 52%).
      double x, y, z;
      do {
        x = uniform(), y = uniform(), z = uniform();
      } while (x * x + y * y + z * z > 1.0);
      noisy.X(i, 3 * t) += radius * x;
      noisy.X(i, 3 * t + 1) += radius * y;
      noisy.X(i, 3 * t + 2) += radius * z;
    }
  return noisy;
}

}  // namespace cager
