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
// vertex: new, or mostly one of the two vertices next to the side on the boundary of the faces
// coded so far (its candidates), else as below. The others spell out three vertices. A vertex is
// "new" (the next id: its position follows), a slot of a small most-recently-used cache, or an
// explicit distance back from the next id. New positions are predicted by the parallelogram rule across the
// shared side (Touma and Gotsman 1998) or, without one, by the previous new vertex; the residual is coded per
// axis.

constexpr uint32_t kFifoSize = 32;  // sides remembered: slot 32 means "no shared side"
constexpr uint32_t kCacheSize = 16; // vertices remembered

struct FifoSide
{
    uint32_t a, b, opposite; // side a -> b of an earlier face whose third vertex is `opposite`
};

// How the previous face was coded: the context of the next face's side code and candidate.
enum PreviousFace : uint32_t
{
    kPreviousExplicit = 0, // none yet, or it spelled out its vertices
    kPreviousNew = 1,      // its third vertex was new
    kPreviousFirst = 2,    // its third vertex was the first candidate
    kPreviousOther = 3,    // another candidate, or a vertex from the cache or by distance
    kPreviousKinds = 4,
};

constexpr uint32_t kMaxCandidates = 3; // the candidate symbol kMaxCandidates means "none of them"
constexpr uint32_t kNoSide = UINT32_MAX;
constexpr uint32_t kWalk = 16; // entries of a vertex's side lists looked at, encoder and decoder alike

struct BaseModels
{
    SymbolModel<6> side[kPreviousKinds];
    BitModel is_new; // a vertex of a face that spells out its vertices
    // A face across a side: whether its third vertex is new, and if not which candidate it is.
    // By how many candidates it has (0, 1, 2 or more) and the larger number of coded faces
    // around the side's ends (a vertex with many is likely to be closed in, not passed by).
    BitModel is_new_across[3][5];
    // By how the previous face was coded, and which end of the side has more coded faces.
    SymbolModel<2> candidate[kPreviousKinds][3];
    BitModel is_cached;
    SymbolModel<4> cache_slot;
    UIntModel back;
    IntModel parallelogram[3];
    IntModel delta[3];
    BitModel crease[9]; // by the crease edges already coded at each end (0, 1, 2 or more)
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

    // The open sides: side k of coded face f (id 3f + k, from faces[3f + k] to faces[3f + (k + 1) % 3])
    // is open while no coded face has its twin, as far as the walks below see. Per vertex the sides
    // leaving it and those reaching it, newest first, as linked lists.
    Vector<uint32_t> out_head, in_head;    // per vertex: the newest side leaving it / reaching it
    Vector<uint32_t> next_out, next_in;    // per side: the next older one of the same list
    Vector<uint8_t> open;                  // per side
    Vector<uint8_t> degree;                // per vertex: coded faces around it, at most 255
    const uint32_t* faces = nullptr;       // the faces coded so far
    uint32_t previous = kPreviousExplicit; // PreviousFace of the last face

    uint32_t to(uint32_t side) const { return faces[side - side % 3 + (side % 3 + 1) % 3]; }

    void addVertex()
    {
        out_head.push_back(kNoSide);
        in_head.push_back(kNoSide);
        degree.push_back(0);
    }

    uint32_t newContext(uint32_t count, uint32_t a, uint32_t b) const
    {
        const uint32_t d = std::max(degree[a], degree[b]);
        return std::min(count, 2u) * 5 + (d <= 2 ? 0 : std::min(d - 2, 4u));
    }

    uint32_t candidateContext(uint32_t a, uint32_t b) const
    {
        return degree[a] > degree[b] ? 0 : degree[a] == degree[b] ? 1 : 2;
    }

    // The third-vertex candidates of a face across the coded side a -> b (the face is b, a, c): the
    // vertices u of open sides u -> a and w of open sides b -> w, the ends of the coded region's
    // boundary next to the side (Edgebreaker's left and right), in list order, without repeats.
    uint32_t candidates(uint32_t a, uint32_t b, uint32_t out[kMaxCandidates]) const
    {
        uint32_t count = 0;
        auto add = [&](uint32_t c)
        {
            if (c == a || c == b || count == kMaxCandidates)
                return;
            for (uint32_t i = 0; i < count; ++i)
                if (out[i] == c)
                    return;
            out[count++] = c;
        };
        uint32_t walked = 0;
        for (uint32_t s = in_head[a]; s != kNoSide && walked < kWalk; s = next_in[s], ++walked)
            if (open[s])
                add(faces[s]);
        walked = 0;
        for (uint32_t s = out_head[b]; s != kNoSide && walked < kWalk; s = next_out[s], ++walked)
            if (open[s])
                add(to(s));
        return count;
    }

    // `faces` holds face f and those before it.
    void finishFace(uint32_t f, uint32_t coded_as)
    {
        const uint32_t* v = faces + size_t(f) * 3;
        for (int k = 0; k < 3; ++k)
        {
            fifo[fifo_head] = {v[k], v[(k + 1) % 3], v[(k + 2) % 3]};
            fifo_head = (fifo_head + 1) % kFifoSize;
            fifo_count = std::min(fifo_count + 1, kFifoSize);
        }
        for (int k = 0; k < 3; ++k)
        {
            touch(v[k]);
            degree[v[k]] = uint8_t(std::min(degree[v[k]] + 1, 255));
        }
        for (uint32_t k = 0; k < 3; ++k)
        {
            const uint32_t side = 3 * f + k, p = v[k], q = v[(k + 1) % 3];
            // Its twin q -> p, if an open one leaves q: both close.
            uint32_t twin = kNoSide, walked = 0;
            for (uint32_t s = out_head[q]; s != kNoSide && walked < kWalk; s = next_out[s], ++walked)
                if (open[s] && to(s) == p)
                {
                    twin = s;
                    break;
                }
            if (twin != kNoSide)
                open[twin] = 0;
            open.push_back(twin == kNoSide);
            next_out.push_back(out_head[p]);
            out_head[p] = side;
            next_in.push_back(in_head[q]);
            in_head[q] = side;
        }
        previous = coded_as;
    }
};

// A base edge's crease flag is coded by the crease edges already coded at its ends, 0, 1 or 2 and
// more each: creases run in chains, so one at an end makes another likely.
uint32_t creaseContext(const Vector<uint8_t>& creases, const Edge& e)
{
    return 3u * creases[e.a] + creases[e.b];
}

void countCrease(Vector<uint8_t>& creases, const Edge& e)
{
    if (e.crease)
    {
        creases[e.a] = uint8_t(std::min(creases[e.a] + 1, 2));
        creases[e.b] = uint8_t(std::min(creases[e.b] + 1, 2));
    }
}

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
    state.faces = base.faces.data();
    auto position = [&](uint32_t v, const int64_t predicted[3], IntModel* m)
    {
        for (int k = 0; k < 3; ++k)
        {
            const int64_t value = base.grid[size_t(v) * 3 + k];
            m[k].encode(rc, int32_t(value - clampGrid(predicted[k], position_bits)));
            state.last[k] = value;
        }
    };
    auto known = [&](uint32_t v)
    {
        const int slot = state.findCached(v);
        rc.bit(models.is_cached, slot >= 0);
        if (slot >= 0)
            models.cache_slot.encode(rc, uint32_t(slot));
        else
            models.back.encode(rc, state.next_vertex - 1 - v);
    };
    auto added = [&](uint32_t v, const int64_t predicted[3], IntModel* m)
    {
        ++state.next_vertex;
        state.addVertex();
        position(v, predicted, m);
    };

    const size_t faces = base.faces.size() / 3;
    for (size_t f = 0; f < faces; ++f)
    {
        const uint32_t* v = &base.faces[f * 3];
        const int slot = state.findSide(v[1], v[0]);
        models.side[state.previous].encode(rc, slot >= 0 ? uint32_t(slot) : kFifoSize);
        uint32_t coded_as = kPreviousExplicit;
        if (slot >= 0)
        {
            const FifoSide& s = state.side(uint32_t(slot));
            uint32_t candidate[kMaxCandidates];
            const uint32_t count = state.candidates(s.a, s.b, candidate);
            const bool is_new = v[2] == state.next_vertex;
            rc.bit((&models.is_new_across[0][0])[state.newContext(count, s.a, s.b)], is_new);
            if (is_new)
            {
                int64_t predicted[3];
                for (int k = 0; k < 3; ++k)
                    predicted[k] = int64_t(base.grid[size_t(s.a) * 3 + k]) + base.grid[size_t(s.b) * 3 + k] -
                                   base.grid[size_t(s.opposite) * 3 + k];
                added(v[2], predicted, models.parallelogram);
                coded_as = kPreviousNew;
            }
            else
            {
                uint32_t index = kMaxCandidates;
                for (uint32_t i = 0; i < count; ++i)
                    if (candidate[i] == v[2])
                        index = i;
                if (count > 0)
                    models.candidate[state.previous][state.candidateContext(s.a, s.b)].encode(rc, index);
                if (index == kMaxCandidates)
                    known(v[2]);
                coded_as = index == 0 ? kPreviousFirst : kPreviousOther;
            }
        }
        else
        {
            for (int k = 0; k < 3; ++k)
            {
                rc.bit(models.is_new, v[k] == state.next_vertex);
                if (v[k] == state.next_vertex)
                    added(v[k], state.last, models.delta);
                else
                    known(v[k]);
            }
        }
        state.finishFace(uint32_t(f), coded_as);
    }
    Vector<uint8_t> creases(base.grid.size() / 3, 0);
    for (const Edge& e : level.edges)
    {
        rc.bit(models.crease[creaseContext(creases, e)], e.crease);
        countCrease(creases, e);
    }
    rc.finish();
}

void encodeBaseRefinement(const Vector<uint32_t>& grid, uint32_t bits, std::vector<uint8_t>& out)
{
    RangeEncoder rc(out);
    for (uint32_t g : grid)
        rc.direct(g & ((1u << bits) - 1), int(bits));
    rc.finish();
}

bool decodeBaseRefinement(const uint8_t* data, size_t size, uint32_t bits, Vector<uint32_t>& grid)
{
    RangeDecoder rc(data, size);
    for (uint32_t& g : grid)
        g = (g << bits) | rc.direct(int(bits));
    return rc.exhausted();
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
    auto known = [&](uint32_t& v)
    {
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
    auto added = [&](uint32_t& v, const int64_t predicted[3], IntModel* m)
    {
        if (state.next_vertex >= vertex_count)
            return failure = "the base mesh references more vertices than it declares", false;
        v = state.next_vertex++;
        base.grid.resize(size_t(state.next_vertex) * 3);
        state.addVertex();
        return position(v, predicted, m);
    };

    for (uint32_t f = 0; f < triangle_count && !failure; ++f)
    {
        base.faces.resize(size_t(f) * 3 + 3);
        state.faces = base.faces.data();
        uint32_t* v = &base.faces[size_t(f) * 3];
        const uint32_t slot = models.side[state.previous].decode(rc);
        uint32_t coded_as = kPreviousExplicit;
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
            uint32_t candidate[kMaxCandidates];
            const uint32_t count = state.candidates(s.a, s.b, candidate);
            if (rc.bit((&models.is_new_across[0][0])[state.newContext(count, s.a, s.b)]))
            {
                int64_t predicted[3];
                for (int k = 0; k < 3; ++k)
                    predicted[k] = int64_t(base.grid[size_t(s.a) * 3 + k]) + base.grid[size_t(s.b) * 3 + k] -
                                   base.grid[size_t(s.opposite) * 3 + k];
                if (!added(v[2], predicted, models.parallelogram))
                    break;
                coded_as = kPreviousNew;
            }
            else
            {
                const uint32_t index =
                    count > 0 ? models.candidate[state.previous][state.candidateContext(s.a, s.b)].decode(rc)
                              : kMaxCandidates;
                if (index < count)
                    v[2] = candidate[index];
                else if (index != kMaxCandidates)
                {
                    failure = "a face names a candidate vertex that does not exist";
                    break;
                }
                else if (!known(v[2]))
                    break;
                coded_as = index == 0 ? kPreviousFirst : kPreviousOther;
            }
        }
        else if (slot == kFifoSize)
        {
            bool ok = true;
            for (int k = 0; k < 3 && ok; ++k)
                ok = rc.bit(models.is_new) ? added(v[k], state.last, models.delta) : known(v[k]);
            if (!ok)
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
        state.finishFace(f, coded_as);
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
    {
        Vector<uint8_t> creases(vertex_count, 0);
        for (Edge& e : level.edges)
        {
            e.crease = uint8_t(rc.bit(models.crease[creaseContext(creases, e)]));
            countCrease(creases, e);
        }
    }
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
                 const uint32_t* order, const uint32_t* ends, uint32_t chunks,
                 std::vector<std::vector<uint8_t>>& out, std::vector<uint32_t>* bytes_at)
{
    LevelModels models;
    const size_t count = coarse.edges.size();
    const size_t first = coarse.vertex_count;
    prepareLevel(state, first, first + count);
    out.assign(chunks, {});
    if (bytes_at)
        bytes_at->assign(count, 0);
    for (uint32_t k = 0; k < chunks; ++k)
    {
        RangeEncoder rc(out[k]);
        for (size_t p = k == 0 ? 0 : ends[k - 1]; p < ends[k]; ++p)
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
            if (bytes_at)
                (*bytes_at)[p] = uint32_t(out[k].size());
        }
        rc.finish();
    }
}

bool decodeLevel(const LevelChunk* chunk_data, uint32_t from, uint32_t available, const Level& coarse,
                 const uint32_t* order, QuantizedCoefficient* coefficients, LevelModels& models,
                 CodingState& state, const char** message)
{
    const size_t count = coarse.edges.size();
    const size_t first = coarse.vertex_count;
    if (from == 0)
        prepareLevel(state, first, first + count);
    const size_t begin = from == 0 ? 0 : chunk_data[from - 1].end;
    const char* failure = nullptr;
    size_t p = begin;
    for (uint32_t k = from; k < available && !failure; ++k)
    {
        RangeDecoder rc(chunk_data[k].data, chunk_data[k].size);
        for (const size_t end = std::min<size_t>(chunk_data[k].end, count); p < end && !failure; ++p)
        {
            const size_t i = order[p];
            const Edge& e = coarse.edges[i];
            QuantizedCoefficient& c = coefficients[p - begin];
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
    if (!failure)
        return true;
    forgetLevelPlaces(uint32_t(first), order, begin, p, state);
    if (message)
        *message = failure;
    return false;
}

void forgetLevelPlaces(uint32_t first, const uint32_t* order, size_t begin, size_t end, CodingState& state)
{
    for (size_t p = begin; p < end; ++p)
    {
        state.magnitude[first + order[p]] = CodingState::kUnknown;
        state.sign[first + order[p]] = 0;
    }
}

} // namespace wavelod::detail
