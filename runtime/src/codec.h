// The payloads of the asset's sections: the base mesh (connectivity, quantized positions, crease
// flags) and each level (one coefficient per new vertex). Encoder and decoder sit side by side and
// share every model, so a change to one is a change to both. docs/format.md describes the streams.
#pragma once

#include "range_coder.h"
#include "subdivision.h"

#include <cstdint>
#include <vector>

namespace wavelod::detail
{

// The base mesh as coded: faces in coding order, each vertex referenced first by the face that
// introduces it (vertex ids rise in order of first use), grid coordinates per vertex.
struct BaseGrid
{
    Vector<uint32_t> faces;
    Vector<uint32_t> grid; // 3 per vertex, each < 2^position_bits
};

struct QuantizedCoefficient
{
    uint8_t vector = 0; // 0: q[0] along the edge normal; 1: q[0..2] along x, y, z
    int32_t q[3] = {0, 0, 0};
};

// What the coders carry from level to level, per vertex: the bit length of its coefficient's
// largest component (base vertices have none: kUnknown), and the sign of its scalar (0 for none,
// a zero or a vector).
struct CodingState
{
    static constexpr uint8_t kUnknown = 255;
    Vector<uint8_t> magnitude;
    Vector<int8_t> sign;
};

// Reorders nothing: the faces must already be in coding order with vertices numbered by first use
// (the cooker's orderForCoding does both). `level` is the base level built from the same faces,
// with its crease flags set.
void encodeBase(const BaseGrid& base, const Level& level, uint32_t position_bits, std::vector<uint8_t>& out);

// Decodes faces and grid coordinates, builds `level` (edges included) and sets its crease flags.
// Returns false on any stream that no encoder writes (message names the reason).
bool decodeBase(const uint8_t* data, size_t size, uint32_t vertex_count, uint32_t triangle_count,
                uint32_t position_bits, BaseGrid& base, Level& level, const char** message);

// The base's refinement chunk (format.md, "Base refinement"): the low `bits` bits of every grid
// coordinate, vertex by vertex, x, y, z. decodeBaseRefinement shifts `grid` (the coarse
// coordinates) up by `bits` and adds them; false on a stream of the wrong length.
void encodeBaseRefinement(const Vector<uint32_t>& grid, uint32_t bits, std::vector<uint8_t>& out);
bool decodeBaseRefinement(const uint8_t* data, size_t size, uint32_t bits, Vector<uint32_t>& grid);

// Level j+1's stream: one coefficient per edge of `coarse` (level j), in the level's coding order
// (levelCodingOrder), cut into runs of consecutive places in it (chunk k codes the places from the
// end of chunk k - 1 to its own end), each its own range-coded stream. The models carry over from
// one chunk to the next, so a chunk decodes only after the ones before it; one chunk is the whole
// level as one stream.

// The coding order of level j+1's coefficients: the edges of `coarse` in order, or (by_ends: the
// format's kFlagOrderedLevels) those whose ends and wings had the larger coefficients first
// (twice the ends' magnitude classes plus the wings', from `state`; ties in edge order). Large
// coefficients gather at the front, so the first chunks of a level bring most of its detail.
void levelCodingOrder(const Level& coarse, const CodingState& state, bool by_ends, Vector<uint32_t>& order);

// `ends` (`chunks` of them, rising, the last the level's new vertex count): where each chunk ends.
// With `bytes_at`, (*bytes_at)[p] gets the bytes its chunk's stream had after place p (less what
// the coder still holds: at most 5 bytes behind).
void encodeLevel(const Level& coarse, const QuantizedCoefficient* coefficients, CodingState& state,
                 const uint32_t* order, const uint32_t* ends, uint32_t chunks,
                 std::vector<std::vector<uint8_t>>& out, std::vector<uint32_t>* bytes_at = nullptr);

constexpr int kMagnitudeClasses = 4;

// A scalar in one magnitude context: a zero flag, a sign in one of three sign contexts, then
// |v| - 1 (IntModel's layout, with the sign split by context).
struct ScalarModel
{
    BitModel zero;
    BitModel sign[3];
    UIntModel magnitude;

    void encode(RangeEncoder& rc, int32_t v, int sign_context)
    {
        rc.bit(zero, v != 0);
        if (v == 0)
            return;
        rc.bit(sign[sign_context], v < 0);
        magnitude.encode(rc, uint32_t(v < 0 ? -int64_t(v) : int64_t(v)) - 1);
    }

    bool decode(RangeDecoder& rc, int32_t& v, int sign_context)
    {
        v = 0;
        if (!rc.bit(zero))
            return true;
        const uint32_t negative = rc.bit(sign[sign_context]);
        uint32_t m;
        if (!magnitude.decode(rc, m) || m >= 0x7FFFFFFFu)
            return false;
        v = negative ? -int32_t(m + 1) : int32_t(m + 1);
        return true;
    }
};

// Every model of a level's stream (codec.cpp, "levels"). They carry over from one chunk to the
// next, so a stream call that has a level's first chunks keeps them (Asset::resume_models) and decodes only
// the chunks that are new.
struct LevelModels
{
    BitModel kind[2];
    ScalarModel scalar[kMagnitudeClasses * kMagnitudeClasses];
    IntModel vector[3];
};

struct LevelChunk
{
    const uint8_t* data;
    size_t size;
    uint32_t end; // a level's chunk: the place in coding order after its last vertex
};

// Decodes the coefficients of level j+1's chunks `from` to `available` - 1, writing the one at
// place p of `order` to coefficients[p - (the end of chunk from - 1)], and extends `state` and
// `models`. From chunk 0 the state of the level is reset first and `models` must be fresh; from a
// later chunk both must be as decoding the chunks before it left them. Returns false on a
// malformed stream, with the level's vertices of those chunks unknown again in `state`.
bool decodeLevel(const LevelChunk* chunk_data, uint32_t from, uint32_t available, const Level& coarse,
                 const uint32_t* order, QuantizedCoefficient* coefficients, LevelModels& models,
                 CodingState& state, const char** message);

// Sets the vertices at places [begin, end) of `order` (level j+1's, whose new vertices start at
// `first`) unknown again in `state`, as they were before their chunk was decoded.
void forgetLevelPlaces(uint32_t first, const uint32_t* order, size_t begin, size_t end, CodingState& state);

// Bounds every coefficient must respect: a larger magnitude means a hostile or broken stream.
constexpr int32_t kMaxCoefficient = (1 << 28) - 1;

} // namespace wavelod::detail
