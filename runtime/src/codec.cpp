#include "codec.h"

#include <algorithm>

namespace wavelod::detail
{

namespace
{

// ---- base mesh -------------------------------------------------------------------------------
//
// Faces are coded one after the other. Most share a side with a recent face: the recent faces'
// sides wait in a FIFO, and such a face is the FIFO slot of that side (reversed) plus its third
// vertex. The others spell out three vertices. A vertex is "new" (the next id: its position
// follows), a slot of a small most-recently-used cache, or an explicit distance back from the next
// id. New positions are predicted by the parallelogram rule across the shared side (Touma and
// Gotsman 1998) or, without one, by the previous new vertex; the residual is coded per axis.

constexpr uint32_t kFifoSize = 32;  // sides remembered: slot 32 means "no shared side"
constexpr uint32_t kCacheSize = 16; // vertices remembered

struct FifoSide
{
    uint32_t a, b, opposite; // side a -> b of an earlier face whose third vertex is `opposite`
};

struct BaseModels
{
    SymbolModel<6> side;
    BitModel is_new[2]; // by whether the face came through a shared side
    BitModel is_cached;
    SymbolModel<4> cache_slot;
    UIntModel back;
    IntModel parallelogram[3];
    IntModel delta[3];
    BitModel crease;
};

struct BaseState
{
    FifoSide fifo[kFifoSize];
    uint32_t fifo_count = 0, fifo_head = 0; // head: where the next side goes
    uint32_t cache[kCacheSize];
    uint32_t cache_count = 0;
    uint32_t next_vertex = 0;
    int64_t last[3] = {0, 0, 0}; // grid of the previous new vertex

    const FifoSide& side(uint32_t slot) const { return fifo[(fifo_head + kFifoSize - 1 - slot) % kFifoSize]; }

    int findSide(uint32_t a, uint32_t b) const
    {
        for (uint32_t s = 0; s < fifo_count; ++s)
            if (side(s).a == a && side(s).b == b)
                return int(s);
        return -1;
    }

    int findCached(uint32_t v) const
    {
        for (uint32_t i = 0; i < cache_count; ++i)
            if (cache[i] == v)
                return int(i);
        return -1;
    }

    void touch(uint32_t v)
    {
        int i = findCached(v);
        uint32_t at = i >= 0 ? uint32_t(i) : std::min(cache_count, kCacheSize - 1);
        if (i < 0 && cache_count < kCacheSize)
            ++cache_count;
        for (; at > 0; --at)
            cache[at] = cache[at - 1];
        cache[0] = v;
    }

    void finishFace(const uint32_t v[3])
    {
        for (int k = 0; k < 3; ++k)
        {
            fifo[fifo_head] = {v[k], v[(k + 1) % 3], v[(k + 2) % 3]};
            fifo_head = (fifo_head + 1) % kFifoSize;
            fifo_count = std::min(fifo_count + 1, kFifoSize);
        }
        for (int k = 0; k < 3; ++k)
            touch(v[k]);
    }
};

int64_t clampGrid(int64_t x, uint32_t bits)
{
    return std::clamp<int64_t>(x, 0, (int64_t(1) << bits) - 1);
}

// ---- levels ----------------------------------------------------------------------------------
//
// Per new vertex, in edge order: a kind bit (context: crease edge), then the scalar or the three
// vector components. A scalar's zero flag and magnitude are coded in one of 16 contexts: the
// magnitude class of the edge's end vertices (the coarser details, which predict the size of this
// one) against that of the new vertices of the edge's faces already coded (the same level's
// neighbours); its sign in one of three more per context, by the signs of those same vertices'
// scalars (a curved part of the surface bends the same way along it).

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

struct LevelModels
{
    BitModel kind[2];
    ScalarModel scalar[kMagnitudeClasses * kMagnitudeClasses];
    IntModel vector[3];
};

uint8_t magnitudeOf(const QuantizedCoefficient& c)
{
    uint32_t m = 0;
    for (int k = 0; k < (c.vector ? 3 : 1); ++k)
        m = std::max(m, uint32_t(c.q[k] < 0 ? -int64_t(c.q[k]) : c.q[k]));
    uint8_t bits = 0;
    while (m != 0 && bits < 31)
    {
        m >>= 1;
        ++bits;
    }
    return bits;
}

int8_t signOf(const QuantizedCoefficient& c)
{
    return int8_t(c.vector || c.q[0] == 0 ? 0 : c.q[0] < 0 ? -1 : 1);
}

struct ScalarContext
{
    int magnitude; // index of the scalar's IntModel and sign models
    int sign;      // 0: the neighbours' scalars lean negative, 1: neither way, 2: positive
};

// The contexts of the scalar of new vertex `i` (on edge e of `coarse`), from what the decoder knows
// before it: the end vertices' coefficients and those of the new vertices already coded on the
// edges of e's faces (the state holds kUnknown for the others).
ScalarContext scalarContext(const Level& coarse, const CodingState& state, size_t i)
{
    const Edge& e = coarse.edges[i];
    int ends = 0, end_count = 0, near = -1, lean = 0;
    for (uint32_t v : {e.a, e.b})
        if (state.magnitude[v] != CodingState::kUnknown)
        {
            ends += state.magnitude[v];
            ++end_count;
            lean += state.sign[v];
        }
    for (uint32_t f : e.face)
    {
        if (f == kNone)
            continue;
        for (int k = 0; k < 3; ++k)
        {
            const uint32_t other = coarse.face_edges[size_t(f) * 3 + size_t(k)];
            const uint32_t v = coarse.vertex_count + other;
            if (other == i || state.magnitude[v] == CodingState::kUnknown)
                continue;
            near = std::max<int>(near, state.magnitude[v]);
            lean += state.sign[v];
        }
    }
    // Each class 0 for none known, else 1 + the ends' rounded mean magnitude or the neighbours'
    // largest, capped (the largest neighbour measured 0.7 % fewer bytes than their mean).
    const int end_class =
        end_count == 0 ? 0 : std::min((ends + end_count / 2) / end_count + 1, kMagnitudeClasses - 1);
    const int near_class = std::min(near + 1, kMagnitudeClasses - 1);
    return {end_class * kMagnitudeClasses + near_class, lean < 0 ? 0 : lean == 0 ? 1 : 2};
}

// The state for a level that adds vertices [first, vertices): those unknown (also after an
// earlier attempt at the same level that failed: the contexts read them).
void prepareLevel(CodingState& state, size_t first, size_t vertices)
{
    state.magnitude.resize(first, CodingState::kUnknown);
    state.magnitude.resize(vertices, CodingState::kUnknown);
    state.sign.resize(first);
    state.sign.resize(vertices, 0);
}

} // namespace

void encodeBase(const BaseGrid& base, const Level& level, uint32_t position_bits, std::vector<uint8_t>& out)
{
    RangeEncoder rc(out);
    BaseModels models;
    BaseState state;
    auto position = [&](uint32_t v, const int64_t predicted[3], IntModel* m)
    {
        for (int k = 0; k < 3; ++k)
        {
            const int64_t value = base.grid[size_t(v) * 3 + k];
            m[k].encode(rc, int32_t(value - clampGrid(predicted[k], position_bits)));
            state.last[k] = value;
        }
    };
    auto reference = [&](uint32_t v, int through_side, const int64_t* predicted)
    {
        rc.bit(models.is_new[through_side], v == state.next_vertex);
        if (v == state.next_vertex)
        {
            ++state.next_vertex;
            position(v, predicted ? predicted : state.last, predicted ? models.parallelogram : models.delta);
            return;
        }
        const int slot = state.findCached(v);
        rc.bit(models.is_cached, slot >= 0);
        if (slot >= 0)
            models.cache_slot.encode(rc, uint32_t(slot));
        else
            models.back.encode(rc, state.next_vertex - 1 - v);
    };

    const size_t faces = base.faces.size() / 3;
    for (size_t f = 0; f < faces; ++f)
    {
        const uint32_t* v = &base.faces[f * 3];
        const int slot = state.findSide(v[1], v[0]);
        models.side.encode(rc, slot >= 0 ? uint32_t(slot) : kFifoSize);
        if (slot >= 0)
        {
            const FifoSide& s = state.side(uint32_t(slot));
            int64_t predicted[3];
            for (int k = 0; k < 3; ++k)
                predicted[k] = int64_t(base.grid[size_t(s.a) * 3 + k]) + base.grid[size_t(s.b) * 3 + k] -
                               base.grid[size_t(s.opposite) * 3 + k];
            reference(v[2], 1, predicted);
        }
        else
        {
            for (int k = 0; k < 3; ++k)
                reference(v[k], 0, nullptr);
        }
        state.finishFace(v);
    }
    for (const Edge& e : level.edges)
        rc.bit(models.crease, e.crease);
    rc.finish();
}

bool decodeBase(const uint8_t* data, size_t size, uint32_t vertex_count, uint32_t triangle_count,
                uint32_t position_bits, BaseGrid& base, Level& level, const char** message)
{
    RangeDecoder rc(data, size);
    BaseModels models;
    BaseState state;
    // Grown as triangles and vertices are decoded, not sized by the declared counts: a stream that
    // fails early then allocates only what it decoded (a 4 KB file declaring 4M triangles had
    // 200 MB zero-filled before its first bad symbol).
    base.faces.clear();
    base.grid.clear();
    const char* failure = nullptr;
    auto position = [&](uint32_t v, const int64_t predicted[3], IntModel* m)
    {
        for (int k = 0; k < 3; ++k)
        {
            int32_t residual;
            if (!m[k].decode(rc, residual))
                return failure = "a position residual is out of range", false;
            const int64_t value = clampGrid(predicted[k], position_bits) + residual;
            if (value < 0 || value >= (int64_t(1) << position_bits))
                return failure = "a base position lies outside the grid", false;
            base.grid[size_t(v) * 3 + k] = uint32_t(value);
            state.last[k] = value;
        }
        return true;
    };
    auto reference = [&](uint32_t& v, int through_side, const int64_t* predicted)
    {
        if (rc.bit(models.is_new[through_side]))
        {
            if (state.next_vertex >= vertex_count)
                return failure = "the base mesh references more vertices than it declares", false;
            v = state.next_vertex++;
            base.grid.resize(size_t(state.next_vertex) * 3);
            return position(v, predicted ? predicted : state.last,
                            predicted ? models.parallelogram : models.delta);
        }
        if (rc.bit(models.is_cached))
        {
            const uint32_t slot = models.cache_slot.decode(rc);
            if (slot >= state.cache_count)
                return failure = "a vertex cache slot is empty", false;
            v = state.cache[slot];
            return true;
        }
        uint32_t back;
        if (!models.back.decode(rc, back) || back >= state.next_vertex)
            return failure = "a vertex reference points before the first vertex", false;
        v = state.next_vertex - 1 - back;
        return true;
    };

    for (uint32_t f = 0; f < triangle_count && !failure; ++f)
    {
        base.faces.resize(size_t(f) * 3 + 3);
        uint32_t* v = &base.faces[size_t(f) * 3];
        const uint32_t slot = models.side.decode(rc);
        if (slot < kFifoSize)
        {
            if (slot >= state.fifo_count)
            {
                failure = "a face refers to a side that was never coded";
                break;
            }
            const FifoSide s = state.side(slot);
            v[0] = s.b;
            v[1] = s.a;
            int64_t predicted[3];
            for (int k = 0; k < 3; ++k)
                predicted[k] = int64_t(base.grid[size_t(s.a) * 3 + k]) + base.grid[size_t(s.b) * 3 + k] -
                               base.grid[size_t(s.opposite) * 3 + k];
            if (!reference(v[2], 1, predicted))
                break;
        }
        else if (slot == kFifoSize)
        {
            if (!reference(v[0], 0, nullptr) || !reference(v[1], 0, nullptr) || !reference(v[2], 0, nullptr))
                break;
        }
        else
        {
            failure = "a face has an unknown side code";
            break;
        }
        if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0])
        {
            failure = "a base triangle repeats a vertex";
            break;
        }
        state.finishFace(v);
        if (rc.overrun())
            failure = "the base mesh stream ends early";
    }
    if (!failure && state.next_vertex != vertex_count)
        failure = "the base mesh declares vertices that no triangle uses";
    if (!failure)
    {
        level.faces = base.faces;
        if (!buildBaseLevel(level, vertex_count))
            failure = "the base mesh has an invalid triangle";
    }
    if (!failure)
        for (Edge& e : level.edges)
            e.crease = uint8_t(rc.bit(models.crease));
    if (!failure && !rc.exhausted())
        failure =
            rc.overrun() ? "the base mesh stream ends early" : "the base mesh stream has bytes left over";
    if (failure && message)
        *message = failure;
    return failure == nullptr;
}

void levelCodingOrder(const Level& coarse, const CodingState& state, bool by_ends, Vector<uint32_t>& order)
{
    const size_t count = coarse.edges.size();
    order.resize(count);
    if (!by_ends)
    {
        for (size_t e = 0; e < count; ++e)
            order[e] = uint32_t(e);
        return;
    }
    // A counting sort, largest key first, edges in order within a key: twice the ends' classes
    // and once those of the wings (the third corners of the edge's faces), unknown counting 0.
    auto cls = [&](uint32_t v)
    {
        return state.magnitude[v] == CodingState::kUnknown ? 0u : uint32_t(state.magnitude[v]);
    };
    auto key = [&](size_t e)
    {
        const Edge& edge = coarse.edges[e];
        uint32_t k = 2 * (cls(edge.a) + cls(edge.b));
        for (uint32_t f : edge.face)
            if (f != kNone)
                for (int c = 0; c < 3; ++c)
                {
                    const uint32_t v = coarse.faces[size_t(f) * 3 + size_t(c)];
                    if (v != edge.a && v != edge.b)
                        k += cls(v);
                }
        return k; // at most 6 * 31
    };
    constexpr uint32_t kKeys = 6 * 31 + 1;
    size_t start[kKeys + 1] = {};
    Vector<uint8_t> slot(count); // kKeys - 1 - key: the largest key first
    for (size_t e = 0; e < count; ++e)
    {
        slot[e] = uint8_t(kKeys - 1 - key(e));
        ++start[slot[e] + 1];
    }
    for (uint32_t k = 1; k <= kKeys; ++k)
        start[k] += start[k - 1];
    for (size_t e = 0; e < count; ++e)
        order[start[slot[e]]++] = uint32_t(e);
}

void encodeLevel(const Level& coarse, const QuantizedCoefficient* coefficients, CodingState& state,
                 const uint32_t* order, uint32_t chunks, std::vector<std::vector<uint8_t>>& out)
{
    LevelModels models;
    const size_t count = coarse.edges.size();
    const size_t first = coarse.vertex_count;
    prepareLevel(state, first, first + count);
    out.assign(chunks, {});
    for (uint32_t k = 0; k < chunks; ++k)
    {
        RangeEncoder rc(out[k]);
        for (size_t p = chunkBegin(count, chunks, k), end = chunkBegin(count, chunks, k + 1); p < end; ++p)
        {
            const size_t i = order[p];
            const Edge& e = coarse.edges[i];
            const QuantizedCoefficient& c = coefficients[i];
            rc.bit(models.kind[e.crease], c.vector);
            if (c.vector)
                for (int d = 0; d < 3; ++d)
                    models.vector[d].encode(rc, c.q[d]);
            else
            {
                const ScalarContext x = scalarContext(coarse, state, i);
                models.scalar[x.magnitude].encode(rc, c.q[0], x.sign);
            }
            state.magnitude[first + i] = magnitudeOf(c);
            state.sign[first + i] = signOf(c);
        }
        rc.finish();
    }
}

bool decodeLevel(const LevelChunk* chunk_data, uint32_t available, uint32_t chunks, const Level& coarse,
                 const uint32_t* order, QuantizedCoefficient* coefficients, CodingState& state,
                 const char** message)
{
    LevelModels models;
    const size_t count = coarse.edges.size();
    const size_t first = coarse.vertex_count;
    prepareLevel(state, first, first + count);
    const char* failure = nullptr;
    for (uint32_t k = 0; k < available && !failure; ++k)
    {
        RangeDecoder rc(chunk_data[k].data, chunk_data[k].size);
        for (size_t p = chunkBegin(count, chunks, k), end = chunkBegin(count, chunks, k + 1);
             p < end && !failure; ++p)
        {
            const size_t i = order[p];
            const Edge& e = coarse.edges[i];
            QuantizedCoefficient& c = coefficients[i];
            c.vector = uint8_t(rc.bit(models.kind[e.crease]));
            bool ok = true;
            if (c.vector)
                for (int d = 0; d < 3; ++d)
                    ok = ok && models.vector[d].decode(rc, c.q[d]);
            else
            {
                const ScalarContext x = scalarContext(coarse, state, i);
                ok = models.scalar[x.magnitude].decode(rc, c.q[0], x.sign);
                c.q[1] = c.q[2] = 0;
            }
            for (int d = 0; d < 3; ++d)
                ok = ok && c.q[d] >= -kMaxCoefficient && c.q[d] <= kMaxCoefficient;
            if (!ok)
                failure = "a coefficient is out of range";
            state.magnitude[first + i] = magnitudeOf(c);
            state.sign[first + i] = signOf(c);
            // A hostile stream can claim millions of vertices in a few bytes: stop at the first overrun.
            if ((p & 1023) == 0 && rc.overrun())
                failure = "the level stream ends early";
        }
        if (!failure && !rc.exhausted())
            failure = rc.overrun() ? "the level stream ends early" : "the level stream has bytes left over";
    }
    if (failure && message)
        *message = failure;
    return failure == nullptr;
}

} // namespace wavelod::detail
