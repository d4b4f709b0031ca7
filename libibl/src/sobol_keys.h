// Private: the scrambling keys of one scrambled Sobol point set (sampling.h):
// one for the index and one per dimension, all drawn from the (seed,
// stream) pair's own splitmix64 state. Exposed for the test that the
// dimensions' keys are independent (a shared key keeps every one-point
// statistic of independent scrambles, so no test of the points sees it).
#pragma once
#include <cstdint>

namespace ibl::detail {

struct SobolKeys {
    std::uint32_t index = 0, dim0 = 0, dim1 = 0;
};
SobolKeys sobolKeys(std::uint64_t seed, std::uint32_t stream);

}  // namespace ibl::detail
