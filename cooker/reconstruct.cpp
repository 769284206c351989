#include "reconstruct.h"

#include "error.h"
#include "parallel.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>

namespace wavelod
{

namespace
{

// ---- the marching cubes case table, generated from one face rule ----
//
// Corner c of a cube sits at (c & 1, c >> 1 & 1, c >> 2 & 1). Edge 4a + k runs along axis a from
// the k-th corner (in increasing index order) whose bit a is 0. A case (bit c set: corner c is
// inside) becomes closed loops of edge crossings: each face is walked counter-clockwise as seen
// from outside the cube, and each crossing into an inside corner is joined to the next crossing
// out of it. Inside corners of an ambiguous face are therefore cut off one by one; the cube on
// the other side of the face walks it the other way and makes the same pairs, so neighbours
// agree. Loops run counter-clockwise seen from outside the surface. (A fuzz test found fans whose
// diagonals lay on a shared face; see addLoop.)

struct CaseTable
{
    std::array<uint8_t, 12> edge_from{}, edge_to{};
    // loops[c]: edge indices, each loop ended by kEnd; a loop that starts with kCentred is
    // triangulated around a vertex at its centre, the others as a fan from their first crossing.
    static constexpr uint8_t kEnd = 0xff, kCentred = 0xfe;
    std::array<std::vector<uint8_t>, 256> loops;
    std::array<uint8_t, 12> edge_faces{}; // bit axis*2+side: the two cube faces an edge lies on

    // A fan's diagonals must not lie on a cube face: the cube across that face could make the same
    // diagonal, and the edge would have four triangles. The fan starts at a crossing whose
    // diagonals all leave its faces, or goes around a centre vertex when no crossing can.
    void addLoop(std::vector<uint8_t>& out, const std::vector<uint8_t>& loop) const
    {
        const size_t n = loop.size();
        for (size_t apex = 0; apex < n; ++apex)
        {
            bool ok = true;
            for (size_t k = 2; k + 1 < n && ok; ++k)
                ok = (edge_faces[loop[apex]] & edge_faces[loop[(apex + k) % n]]) == 0;
            if (ok)
            {
                for (size_t k = 0; k < n; ++k)
                    out.push_back(loop[(apex + k) % n]);
                out.push_back(kEnd);
                return;
            }
        }
        out.push_back(kCentred);
        out.insert(out.end(), loop.begin(), loop.end());
        out.push_back(kEnd);
    }

    int edgeBetween(int a, int b) const
    {
        for (int e = 0; e < 12; ++e)
            if ((edge_from[size_t(e)] == a && edge_to[size_t(e)] == b) ||
                (edge_from[size_t(e)] == b && edge_to[size_t(e)] == a))
                return e;
        return -1;
    }

    CaseTable()
    {
        for (int axis = 0; axis < 3; ++axis)
        {
            int k = 0;
            for (int c = 0; c < 8; ++c)
                if (!(c >> axis & 1))
                {
                    edge_from[size_t(axis * 4 + k)] = uint8_t(c);
                    edge_to[size_t(axis * 4 + k)] = uint8_t(c | (1 << axis));
                    ++k;
                }
        }
        for (int e = 0; e < 12; ++e)
        {
            const int axis = e / 4, corner = edge_from[size_t(e)];
            for (int other = 0; other < 3; ++other)
                if (other != axis)
                    edge_faces[size_t(e)] |= uint8_t(1 << (other * 2 + (corner >> other & 1)));
        }
        // Faces as corner cycles, counter-clockwise seen from outside.
        const int faces[6][4] = {
            {0, 4, 6, 2}, // x = 0, outward -x
            {1, 3, 7, 5}, // x = 1
            {0, 1, 5, 4}, // y = 0
            {2, 6, 7, 3}, // y = 1
            {0, 2, 3, 1}, // z = 0
            {4, 5, 7, 6}, // z = 1
        };
        for (int mask = 0; mask < 256; ++mask)
        {
            int next[12];
            std::fill(next, next + 12, -1);
            for (const auto& face : faces)
            {
                // Crossings in walking order, with whether they enter an inside corner.
                int crossing[4], count = 0;
                bool entry[4];
                for (int i = 0; i < 4; ++i)
                {
                    int a = face[i], b = face[(i + 1) % 4];
                    bool in_a = mask >> a & 1, in_b = mask >> b & 1;
                    if (in_a != in_b)
                    {
                        crossing[count] = edgeBetween(a, b);
                        entry[count] = in_b;
                        ++count;
                    }
                }
                for (int i = 0; i < count; ++i)
                    if (entry[i])
                        next[crossing[i]] = crossing[(i + 1) % count];
            }
            bool used[12] = {};
            for (int start = 0; start < 12; ++start)
            {
                if (next[start] < 0 || used[start])
                    continue;
                std::vector<uint8_t> loop;
                for (int e = start; !used[e]; e = next[e])
                {
                    used[e] = true;
                    loop.push_back(uint8_t(e));
                }
                addLoop(loops[size_t(mask)], loop);
            }
        }
    }
};

const CaseTable& caseTable()
{
    static const CaseTable table;
    return table;
}

// ---- the band: an open-addressing hash of voxel corners ----

constexpr uint64_t kEmpty = ~uint64_t(0);
constexpr int kAxisBits = 20; // a million voxels along each axis

uint64_t cornerKey(int64_t x, int64_t y, int64_t z)
{
    return uint64_t(x) | (uint64_t(y) << kAxisBits) | (uint64_t(z) << (2 * kAxisBits));
}

struct Accumulator
{
    float weighted_distance = 0.0f;
    float weight = 0.0f;
};

class CornerTable
{
public:
    explicit CornerTable(size_t capacity = 1 << 16) { resize(capacity); }

    Accumulator& at(uint64_t key)
    {
        if ((size_ + 1) * 2 > keys_.size())
            resize(keys_.size() * 2);
        return values_[slot(key, true)];
    }

    const Accumulator* find(uint64_t key) const
    {
        size_t s = slot(key, false);
        return s == SIZE_MAX ? nullptr : &values_[s];
    }

    template <typename F> void forEach(F&& f) const
    {
        for (size_t i = 0; i < keys_.size(); ++i)
            if (keys_[i] != kEmpty)
                f(keys_[i], values_[i]);
    }

    size_t size() const { return size_; }

private:
    static size_t hash(uint64_t key)
    {
        key ^= key >> 33;
        key *= 0xff51afd7ed558ccdull;
        key ^= key >> 33;
        return size_t(key);
    }

    size_t slot(uint64_t key, bool insert) const
    {
        const size_t mask = keys_.size() - 1;
        for (size_t i = hash(key) & mask;; i = (i + 1) & mask)
        {
            if (keys_[i] == key)
                return i;
            if (keys_[i] == kEmpty)
            {
                if (!insert)
                    return SIZE_MAX;
                const_cast<CornerTable*>(this)->keys_[i] = key;
                ++const_cast<CornerTable*>(this)->size_;
                return i;
            }
        }
    }

    void resize(size_t capacity)
    {
        std::vector<uint64_t> keys(capacity, kEmpty);
        std::vector<Accumulator> values(capacity);
        keys.swap(keys_);
        values.swap(values_);
        size_ = 0;
        for (size_t i = 0; i < keys.size(); ++i)
            if (keys[i] != kEmpty)
                values_[slot(keys[i], true)] = values[i];
    }

    std::vector<uint64_t> keys_;
    std::vector<Accumulator> values_;
    size_t size_ = 0;
};

// City-block distance (in pixels) of every valid pixel to the nearest invalid pixel or the border.
std::vector<float> borderDistance(const RangeImage& image)
{
    const uint32_t W = image.cols, H = image.rows;
    std::vector<float> d(size_t(W) * H);
    for (uint32_t r = 0; r < H; ++r)
        for (uint32_t c = 0; c < W; ++c)
        {
            size_t i = image.index(r, c);
            d[i] = image.valid[i] ? std::min({float(r + 1), float(c + 1), float(H - r), float(W - c)}) : 0.0f;
        }
    for (uint32_t r = 0; r < H; ++r)
        for (uint32_t c = 0; c < W; ++c)
        {
            size_t i = image.index(r, c);
            if (r > 0)
                d[i] = std::min(d[i], d[i - W] + 1.0f);
            if (c > 0)
                d[i] = std::min(d[i], d[i - 1] + 1.0f);
        }
    for (uint32_t r = H; r-- > 0;)
        for (uint32_t c = W; c-- > 0;)
        {
            size_t i = image.index(r, c);
            if (r + 1 < H)
                d[i] = std::min(d[i], d[i + W] + 1.0f);
            if (c + 1 < W)
                d[i] = std::min(d[i], d[i + 1] + 1.0f);
        }
    return d;
}

// Median of (neighbour distance / depth): the scanner's angular pitch, from the image itself.
float angularPitch(const RangeImage& image)
{
    std::vector<float> ratios;
    for (uint32_t r = 0; r < image.rows; ++r)
        for (uint32_t c = 0; c + 1 < image.cols; c += 3)
        {
            size_t i = image.index(r, c);
            if (image.valid[i] && image.valid[i + 1])
            {
                float depth = glm::length(image.points[i]);
                if (depth > 0.0f)
                    ratios.push_back(glm::length(image.points[i + 1] - image.points[i]) / depth);
            }
        }
    if (ratios.empty())
        return 0.0f;
    std::nth_element(ratios.begin(), ratios.begin() + long(ratios.size() / 2), ratios.end());
    return ratios[ratios.size() / 2];
}

} // namespace

std::vector<glm::vec3> latticeNormals(const RangeImage& image, float max_edge)
{
    const uint32_t W = image.cols, H = image.rows;
    std::vector<glm::vec3> normals(size_t(W) * H, glm::vec3(0.0f));
    const float pitch = angularPitch(image);
    for (uint32_t r = 0; r < H; ++r)
        for (uint32_t c = 0; c < W; ++c)
        {
            const size_t i = image.index(r, c);
            if (!image.valid[i])
                continue;
            const glm::vec3 p = image.points[i];
            const float limit = max_edge * pitch * glm::length(p);
            // Neighbours right, up, left, down (up is the previous row); triangles between
            // consecutive ones, as in the paper's Fig. 2.
            const int dr[4] = {0, -1, 0, 1}, dc[4] = {1, 0, -1, 0};
            glm::vec3 q[4] = {};
            bool ok[4];
            for (int k = 0; k < 4; ++k)
            {
                int64_t rr = int64_t(r) + dr[k], cc = int64_t(c) + dc[k];
                ok[k] = rr >= 0 && cc >= 0 && rr < H && cc < W &&
                        image.valid[image.index(uint32_t(rr), uint32_t(cc))];
                if (ok[k])
                {
                    q[k] = image.points[image.index(uint32_t(rr), uint32_t(cc))];
                    ok[k] = glm::length(q[k] - p) <= limit;
                }
            }
            glm::vec3 sum(0.0f);
            for (int k = 0; k < 4; ++k)
            {
                int l = (k + 1) % 4;
                if (!ok[k] || !ok[l] || glm::length(q[l] - q[k]) > limit)
                    continue;
                glm::vec3 n = glm::cross(q[k] - p, q[l] - p);
                float len = glm::length(n);
                if (len > 0.0f)
                    sum += n / len;
            }
            float len = glm::length(sum);
            if (!(len > 0.0f))
                continue;
            glm::vec3 n = sum / len;
            if (glm::dot(n, p) > 0.0f) // toward the scanner, which sits at the origin
                n = -n;
            normals[i] = n;
        }
    return normals;
}

Mesh reconstructFromScans(const ScanSet& scans, const ReconstructOptions& options,
                          ReconstructReport* report_out)
{
    const auto start = std::chrono::steady_clock::now();
    ReconstructReport report;

    // World-space oriented points with their weights.
    struct Sample
    {
        glm::vec3 p, n;
        float w;
    };
    std::vector<Sample> samples;
    std::vector<float> spacings;
    Bounds bounds;
    for (const RangeImage& image : scans.images)
    {
        const std::vector<glm::vec3> normals = latticeNormals(image, options.max_edge);
        const std::vector<float> border = borderDistance(image);
        const float pitch = angularPitch(image);
        for (size_t i = 0; i < image.points.size(); ++i)
        {
            if (!image.valid[i])
                continue;
            if (normals[i] == glm::vec3(0.0f))
            {
                ++report.skipped_points;
                continue;
            }
            const glm::vec3 p = image.points[i];
            const float depth = glm::length(p);
            const float facing = depth > 0.0f ? glm::dot(normals[i], -p / depth) : 0.0f;
            float w = facing * std::min(1.0f, border[i] / std::max(options.border_pixels, 1.0f));
            if (!image.confidence.empty())
                w *= std::max(image.confidence[i], 0.0f);
            if (!(w > 0.0f))
                continue;
            Sample s{image.worldPoint(i), image.pose.rotation * normals[i], w};
            samples.push_back(s);
            bounds.extend(s.p);
            spacings.push_back(pitch * depth);
        }
    }
    if (samples.empty())
        throw Error("the scans hold no usable point (no valid lattice point with a lattice triangle)");
    report.points = samples.size();

    float voxel = options.voxel;
    if (!(voxel > 0.0f))
    {
        std::nth_element(spacings.begin(), spacings.begin() + long(spacings.size() / 2), spacings.end());
        voxel = std::max(2.0f * spacings[spacings.size() / 2], float(bounds.diagonal()) * 1e-5f);
    }
    report.voxel = voxel;
    const float band = options.band * voxel, reach = options.footprint * voxel;
    const glm::vec3 origin = bounds.min - glm::vec3(band + 2.0f * voxel);
    const glm::vec3 extent = (bounds.max - origin) / voxel + glm::vec3(band / voxel + 4.0f);
    if (extent.x >= float(1 << kAxisBits) || extent.y >= float(1 << kAxisBits) ||
        extent.z >= float(1 << kAxisBits))
        throw Error("the voxel is too small for the scans' extent (over 2^20 voxels along an axis)");

    // Each point's tangent plane writes its signed distance to the corners near its normal line,
    // within the band, weighted by the point's weight and a falloff across the line. Threads
    // split the points and merge their tables.
    const unsigned threads = threadCount(options.threads, samples.size(), 4096);
    std::vector<CornerTable> tables(threads);
    auto splat = [&](unsigned part)
    {
        CornerTable& table = tables[part];
        uint64_t seen[256];
        for (size_t i = part; i < samples.size(); i += threads)
        {
            const Sample& s = samples[i];
            int seen_count = 0;
            for (float t = -band; t <= band + 1e-6f * voxel; t += 0.5f * voxel)
            {
                const glm::vec3 x = (s.p + s.n * t - origin) / voxel;
                const int64_t bx = int64_t(std::floor(x.x)), by = int64_t(std::floor(x.y)),
                              bz = int64_t(std::floor(x.z));
                for (int c = 0; c < 8; ++c)
                {
                    const int64_t cx = bx + (c & 1), cy = by + (c >> 1 & 1), cz = bz + (c >> 2 & 1);
                    const uint64_t key = cornerKey(cx, cy, cz);
                    bool dup = false;
                    for (int k = 0; k < seen_count && !dup; ++k)
                        dup = seen[k] == key;
                    if (dup || seen_count == 256)
                        continue;
                    seen[seen_count++] = key;
                    const glm::vec3 corner = origin + glm::vec3(float(cx), float(cy), float(cz)) * voxel;
                    const glm::vec3 offset = corner - s.p;
                    const float d = glm::dot(offset, s.n);
                    const float across = glm::length(offset - s.n * d);
                    if (std::fabs(d) > band || across > reach)
                        continue;
                    const float falloff = 1.0f - (across / reach) * (across / reach);
                    Accumulator& a = table.at(key);
                    a.weighted_distance += s.w * falloff * d;
                    a.weight += s.w * falloff;
                }
            }
        }
    };
    runParts(threads, [&](unsigned part, unsigned) { splat(part); });
    CornerTable& table = tables[0];
    for (unsigned t = 1; t < threads; ++t)
        tables[t].forEach(
            [&](uint64_t key, const Accumulator& a)
            {
                Accumulator& into = table.at(key);
                into.weighted_distance += a.weighted_distance;
                into.weight += a.weight;
            });
    report.corners = table.size();

    // Marching cubes over every cube whose eight corners were seen. Crossing vertices are shared
    // through a table keyed by (lower corner, axis).
    const CaseTable& cases = caseTable();
    const uint64_t axis_mask = (uint64_t(1) << kAxisBits) - 1;
    Mesh mesh;
    CornerTable vertex_ids; // weighted_distance holds the vertex index, as bits
    const float min_weight = options.min_weight;
    auto value = [&](uint64_t key, float& d)
    {
        const Accumulator* a = table.find(key);
        if (!a || a->weight < min_weight)
            return false;
        d = a->weighted_distance / a->weight;
        if (std::fabs(d) < 1e-6f * voxel) // no corner exactly on the surface: no zero-length edges
            d = 1e-6f * voxel;
        return true;
    };
    table.forEach(
        [&](uint64_t key, const Accumulator&)
        {
            const int64_t x = int64_t(key & axis_mask), y = int64_t(key >> kAxisBits & axis_mask),
                          z = int64_t(key >> (2 * kAxisBits) & axis_mask);
            float d[8];
            uint64_t keys[8];
            int mask = 0;
            for (int c = 0; c < 8; ++c)
            {
                keys[c] = cornerKey(x + (c & 1), y + (c >> 1 & 1), z + (c >> 2 & 1));
                if (!value(keys[c], d[c]))
                    return;
                mask |= int(d[c] < 0.0f) << c;
            }
            ++report.cubes;
            const std::vector<uint8_t>& loops = cases.loops[size_t(mask)];
            uint32_t loop[12];
            int n = 0;
            bool centred = false;
            for (uint8_t e : loops)
            {
                if (e == CaseTable::kCentred)
                {
                    centred = true;
                    continue;
                }
                if (e != CaseTable::kEnd)
                {
                    const int a = cases.edge_from[e], b = cases.edge_to[e];
                    const uint64_t edge_key = keys[a] | (uint64_t(e / 4) << 62);
                    Accumulator& slot = vertex_ids.at(edge_key);
                    if (slot.weight == 0.0f)
                    {
                        // A crossing is kept a hundredth of the edge away from its corners: crossings
                        // next to one corner would otherwise nearly coincide and leave triangles of
                        // no area.
                        const float t = std::clamp(d[a] / (d[a] - d[b]), 0.01f, 0.99f);
                        const glm::vec3 pa = origin + glm::vec3(float(x + (a & 1)), float(y + (a >> 1 & 1)),
                                                                float(z + (a >> 2 & 1))) *
                                                          voxel;
                        const glm::vec3 pb = origin + glm::vec3(float(x + (b & 1)), float(y + (b >> 1 & 1)),
                                                                float(z + (b >> 2 & 1))) *
                                                          voxel;
                        uint32_t index = uint32_t(mesh.positions.size());
                        mesh.positions.push_back(pa + (pb - pa) * t);
                        std::memcpy(&slot.weighted_distance, &index, 4);
                        slot.weight = 1.0f;
                    }
                    uint32_t index;
                    std::memcpy(&index, &slot.weighted_distance, 4);
                    loop[n++] = index;
                    continue;
                }
                if (centred)
                {
                    glm::vec3 centre(0.0f);
                    for (int i = 0; i < n; ++i)
                        centre += mesh.positions[loop[i]];
                    const uint32_t c = uint32_t(mesh.positions.size());
                    mesh.positions.push_back(centre / float(n));
                    for (int i = 0; i < n; ++i)
                        mesh.indices.insert(mesh.indices.end(), {c, loop[i], loop[(i + 1) % n]});
                }
                else
                    for (int i = 1; i + 1 < n; ++i)
                        if (loop[0] != loop[i] && loop[i] != loop[i + 1] && loop[0] != loop[i + 1])
                            mesh.indices.insert(mesh.indices.end(), {loop[0], loop[i], loop[i + 1]});
                n = 0;
                centred = false;
            }
        });
    report.triangles = mesh.triangleCount();
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (report_out)
        *report_out = report;
    return mesh;
}

} // namespace wavelod
