#pragma once
/// \file
/// Synthetic noise for robustness studies (Thiery et al. 2012, section 6.2:
/// every vertex displaced randomly within a fraction of the diagonal).

#include <cager/mesh.hpp>
#include <cager/types.hpp>

namespace cager {

/// Displaces every point of every frame by an independent random vector drawn
/// uniformly in the ball of radius `sigma_fraction * diag`, diag the
/// bounding-box diagonal of frame `reference_frame` of the input.
/// The draws come from a fixed 64-bit Mersenne Twister seeded by `seed` and
/// turned into doubles by hand, so a seed gives the same noise on every
/// platform and standard library. sigma_fraction = 0 returns the input.
/// Throws InvalidInputError if sigma_fraction is negative or not finite, or
/// the reference frame is out of range.
Sequence add_noise(const Sequence& sequence, double sigma_fraction, unsigned seed,
                   Index reference_frame = 0);

}  // namespace cager
