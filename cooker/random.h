// Counter-based random numbers: a value per (seed, index) that does not depend on the order or
// the thread the indices are visited in, so sampling and scanning are deterministic.
#pragma once

#include <cstdint>

namespace wavelod
{

// SplitMix64's finaliser (Steele, Lea, Flood 2014): a good 64-bit mix of x.
inline uint64_t splitmix64(uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

// The top 53 bits as a double in [0, 1).
inline double unitDouble(uint64_t bits)
{
    return double(bits >> 11) * (1.0 / 9007199254740992.0);
}

} // namespace wavelod
