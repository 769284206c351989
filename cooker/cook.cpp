#include "cook.h"

#include "bvh.h"
#include "distance.h"

#include "error.h"

#include "codec.h"
#include "crc32.h"
#include "subdivision.h"
#include "wavelod/format.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>
#include <unordered_map>

namespace wavelod
{

namespace
{

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start)
{
    return std::chrono::duration<double>(Clock::now() - start).count();
}

uint64_t sideKey(uint32_t a, uint32_t b)
{
    return (uint64_t(a) << 32) | b;
}

// How many chunks level j's section comes in: one per min_chunk_bytes of its single stream, at
// most CookOptions::max_chunks and one per new vertex.
uint32_t levelChunkCount(size_t stream_bytes, size_t vertices, const CookOptions& options)
{
    const size_t by_bytes = options.min_chunk_bytes > 0 ? stream_bytes / options.min_chunk_bytes : 1;
    const size_t most = std::min<size_t>({options.max_chunks, format::kMaxChunks, vertices});
    return uint32_t(std::clamp<size_t>(by_bytes, 1, std::max<size_t>(most, 1)));
}

// Header::base_refinement_bits: as asked (at most what the format allows and leaves the coarse
// grid a bit), or (asked < 0) the largest whose coarse cell, 2^r steps, is at most half the base's
// RMS distance to the input, `base_steps` steps.
uint32_t baseRefinementBits(int asked, double base_steps, uint32_t position_bits)
{
    const uint32_t most = std::min(format::kMaxRefinementBits, position_bits - 1);
    if (asked >= 0)
        return std::min(uint32_t(asked), most);
    uint32_t r = 0;
    while (r < most && double(uint32_t(2) << r) <= 0.5 * base_steps)
        ++r;
    return r;
}

// Where level j's chunks end in its coding order: chunk k takes chunk_growth^k shares of the
// level's single stream, `bytes_at` (its bytes after each place), and at least one vertex. As many
// chunks as levelChunkCount allows and leaves the smallest share min_chunk_bytes (so that a large
// growth or count does not cut chunks of a few bytes, each paying its 12 of directory).
std::vector<uint32_t> levelChunkEnds(const std::vector<uint32_t>& bytes_at, size_t stream_bytes,
                                     const CookOptions& options)
{
    const size_t count = bytes_at.size();
    const double growth = std::clamp(options.chunk_growth, 1e-3, 1e3);
    std::vector<double> share;
    double total = 0.0;
    for (uint32_t n = levelChunkCount(stream_bytes, count, options); n >= 1; --n)
    {
        share.assign(n, 0.0);
        total = 0.0;
        for (uint32_t k = 0; k < n; ++k)
            total += share[k] = std::pow(growth, double(k));
        const double smallest = *std::min_element(share.begin(), share.end());
        if (n == 1 || double(stream_bytes) * smallest / total >= double(options.min_chunk_bytes))
            break;
    }
    const uint32_t n = uint32_t(share.size());
    std::vector<uint32_t> ends(n, uint32_t(count));
    double reached = 0.0;
    size_t p = 0;
    for (uint32_t k = 0; k + 1 < n; ++k)
    {
        reached += share[k];
        const double target = double(stream_bytes) * reached / total;
        while (p < count && double(bytes_at[p]) < target)
            ++p;
        // The place that reaches the target ends the chunk; every chunk keeps one vertex at least.
        const size_t low = k == 0 ? 1 : size_t(ends[k - 1]) + 1, high = count - (n - 1 - k);
        ends[k] = uint32_t(std::clamp(p + 1, low, high));
    }
    return ends;
}

// A chunked section (format::Header::chunked_levels, or the base refined later): the chunk
// directory (count, sizes, CRCs and, for a level, `ends`; its own CRC), then the chunks
// (runtime/include/wavelod/format.h). No `ends`: the base's directory.
std::vector<uint8_t> chunkedSection(const std::vector<std::vector<uint8_t>>& chunks,
                                    const std::vector<uint32_t>& ends)
{
    const uint32_t n = uint32_t(chunks.size());
    const size_t stride = ends.empty() ? sizeof(format::BaseChunkEntry) : sizeof(format::ChunkEntry);
    std::vector<uint8_t> out(format::chunkDirectoryBytes(n, stride));
    std::memcpy(out.data(), &n, 4);
    for (uint32_t k = 0; k < n; ++k)
    {
        const format::ChunkEntry e{uint32_t(chunks[k].size()),
                                   detail::crc32(chunks[k].data(), chunks[k].size()),
                                   ends.empty() ? 0 : ends[k]};
        std::memcpy(out.data() + 4 + size_t(k) * stride, &e, stride);
    }
    const uint32_t crc = detail::crc32(out.data(), out.size() - 4);
    std::memcpy(out.data() + out.size() - 4, &crc, 4);
    for (const std::vector<uint8_t>& c : chunks)
        out.insert(out.end(), c.begin(), c.end());
    return out;
}

} // namespace

Mesh levelMesh(const Asset* asset, uint32_t level)
{
    Mesh m;
    const float* p = assetPositions(asset);
    m.positions.resize(levelVertexCount(asset, level));
    for (size_t v = 0; v < m.positions.size(); ++v)
        m.positions[v] = glm::vec3(p[v * 3], p[v * 3 + 1], p[v * 3 + 2]);
    const uint32_t* indices = levelIndices(asset, level);
    m.indices.assign(indices, indices + levelTriangleCount(asset, level) * 3);
    return m;
}

BaseMesh orderForCoding(const BaseMesh& base)
{
    const size_t faces = base.mesh.triangleCount();
    const std::vector<uint32_t>& in = base.mesh.indices;
    std::unordered_map<uint64_t, uint32_t> side_face; // directed side (a, b) -> face
    side_face.reserve(faces * 3);
    for (uint32_t f = 0; f < faces; ++f)
        for (int k = 0; k < 3; ++k)
            side_face.emplace(sideKey(in[f * 3 + size_t(k)], in[f * 3 + size_t(k + 1) % 3]), f);

    // The same FIFO of recent sides the base coder keeps (runtime/src/codec.cpp): a face reached
    // across one of them costs a few bits.
    constexpr size_t kFifo = 32;
    std::vector<std::array<uint32_t, 2>> fifo; // most recent last
    std::vector<uint8_t> visited(faces, 0);
    std::vector<uint32_t> order;
    std::vector<uint32_t> rotated; // faces in order, rotated
    order.reserve(faces);
    rotated.reserve(faces * 3);
    size_t seed = 0;
    while (order.size() < faces)
    {
        uint32_t face = UINT32_MAX;
        int rotation = 0;
        for (size_t s = fifo.size(); s-- > 0 && face == UINT32_MAX;)
        {
            auto it = side_face.find(sideKey(fifo[s][1], fifo[s][0]));
            if (it == side_face.end() || visited[it->second])
                continue;
            face = it->second;
            for (int k = 0; k < 3; ++k)
                if (in[face * 3 + size_t(k)] == fifo[s][1])
                    rotation = k;
        }
        if (face == UINT32_MAX)
        {
            while (visited[seed])
                ++seed;
            face = uint32_t(seed);
        }
        visited[face] = 1;
        order.push_back(face);
        uint32_t v[3];
        for (int k = 0; k < 3; ++k)
            v[k] = in[face * 3 + size_t(rotation + k) % 3];
        rotated.insert(rotated.end(), v, v + 3);
        for (int k = 0; k < 3; ++k)
        {
            fifo.push_back({v[k], v[(k + 1) % 3]});
            if (fifo.size() > kFifo)
                fifo.erase(fifo.begin());
        }
    }

    // Vertices by first use.
    std::vector<uint32_t> new_id(base.mesh.positions.size(), UINT32_MAX);
    std::vector<uint32_t> old_id;
    for (uint32_t& v : rotated)
    {
        if (new_id[v] == UINT32_MAX)
        {
            new_id[v] = uint32_t(old_id.size());
            old_id.push_back(v);
        }
        v = new_id[v];
    }

    BaseMesh out;
    out.mesh.indices = std::move(rotated);
    for (uint32_t v : old_id)
    {
        out.mesh.positions.push_back(base.mesh.positions[v]);
        out.source_vertex.push_back(v < base.source_vertex.size() ? base.source_vertex[v] : UINT32_MAX);
    }
    for (uint32_t f : order)
        out.triangle_error.push_back(base.triangle_error[f]);
    for (uint32_t v : base.feature_edges)
        out.feature_edges.push_back(new_id[v]);
    out.input_feature_edges = base.input_feature_edges;
    out.covers.order = base.covers.order;
    out.covers.position = base.covers.position;
    out.covers.range_offsets.push_back(0);
    for (uint32_t f : order)
    {
        for (uint32_t r = base.covers.range_offsets[f]; r < base.covers.range_offsets[f + 1]; ++r)
            out.covers.ranges.push_back(base.covers.ranges[r]);
        out.covers.range_offsets.push_back(uint32_t(out.covers.ranges.size()));
        out.covers.bounds.push_back(base.covers.bounds[f]);
    }
    return out;
}

namespace
{

// The base mesh the options ask for, in coding order, with the seconds it took.
struct Decimated
{
    BaseMesh base;
    DecimateReport report;
    double seconds = 0.0;
};

Decimated decimateForCook(const Mesh& input, const CookOptions& options)
{
    const auto start = Clock::now();
    DecimateOptions decimate_options = options.decimate;
    decimate_options.progress = [&](double f)
    {
        if (options.progress)
            options.progress("base mesh", f);
    };
    Decimated d;
    d.base = orderForCoding(decimate(input, decimate_options, &d.report));
    d.seconds = secondsSince(start);
    return d;
}

// The finest level's RMS distance to the input that the cook aims for (CookOptions::fidelity).
double fidelityTarget(const CookOptions& options)
{
    return options.fidelity > 0.0 ? options.fidelity : 2.0 * options.precision;
}

template <typename T> bool sameBytes(const std::vector<T>& a, const std::vector<T>& b)
{
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Everything of a base that the cook reads.
bool sameBase(const BaseMesh& a, const BaseMesh& b)
{
    return sameBytes(a.mesh.indices, b.mesh.indices) && sameBytes(a.mesh.positions, b.mesh.positions) &&
           sameBytes(a.source_vertex, b.source_vertex) && sameBytes(a.triangle_error, b.triangle_error) &&
           sameBytes(a.feature_edges, b.feature_edges) && sameBytes(a.input_feature_edges, b.input_feature_edges) &&
           sameBytes(a.covers.order, b.covers.order) && sameBytes(a.covers.position, b.covers.position) &&
           sameBytes(a.covers.range_offsets, b.covers.range_offsets) &&
           sameBytes(a.covers.ranges, b.covers.ranges) && sameBytes(a.covers.bounds, b.covers.bounds);
}

// One cook on a base made by decimateForCook with the same options, with options.regular.prediction
// (CookOptions::smallest_prediction is cookAsset's).
std::vector<uint8_t> cookOnce(const Mesh& input, const CookOptions& options, Decimated decimated,
                              CookReport* report_out, RegularMesh* regular_out)
{
    const auto start = Clock::now();
    auto progress = [&](const char* stage, double fraction)
    {
        if (options.progress)
            options.progress(stage, fraction);
    };
    CookReport report;
    report.input_vertices = input.vertexCount();
    report.input_triangles = input.triangleCount();

    // The base's positions on the grid the runtime decodes.
    report.decimate = std::move(decimated.report);
    BaseMesh base = std::move(decimated.base);
    if (base.mesh.triangleCount() > format::kMaxBaseTriangles)
        throw Error("the base mesh has " + std::to_string(base.mesh.triangleCount()) +
                    " triangles, more than the format's " + std::to_string(format::kMaxBaseTriangles) +
                    "; ask for a smaller base");
    const Bounds bounds = computeBounds(input);
    report.diagonal = bounds.diagonal();
    const float step = float(options.precision * std::max(report.diagonal, 1e-30));
    const glm::vec3 extent = bounds.size();
    uint32_t position_bits = 1;
    const double cells = std::ceil(double(std::max({extent.x, extent.y, extent.z})) / double(step)) + 1.0;
    while (position_bits < format::kMaxPositionBits && double(uint64_t(1) << position_bits) < cells)
        ++position_bits;
    if (double(uint64_t(1) << position_bits) < cells || !std::isfinite(step) || step <= 0.0f)
        throw Error("the mesh's extent needs more than " + std::to_string(format::kMaxPositionBits) +
                    " bits per coordinate at this precision");
    const uint32_t grid_max = (uint32_t(1) << position_bits) - 1;
    detail::BaseGrid grid;
    grid.faces.assign(base.mesh.indices.begin(), base.mesh.indices.end());
    grid.grid.resize(base.mesh.positions.size() * 3);
    for (size_t v = 0; v < base.mesh.positions.size(); ++v)
        for (int k = 0; k < 3; ++k)
        {
            const double q = std::nearbyint(double(base.mesh.positions[v][k] - bounds.min[k]) / double(step));
            const uint32_t g = uint32_t(std::clamp(q, 0.0, double(grid_max)));
            grid.grid[v * 3 + size_t(k)] = g;
            base.mesh.positions[v][k] = detail::dequantize(bounds.min[k], g, step);
        }
    report.seconds_base = decimated.seconds + secondsSince(start);

    // Regular mesh, coefficients and sections for one prediction; fills the level parts of `r`.
    auto levelsOnce =
        [&](Prediction prediction, double growth, CookReport& r, RegularMesh& regular, const char* stage)
    {
        progress(stage, 0.0);
        const auto regular_start = Clock::now();
        RegularMeshOptions regular_options = options.regular;
        regular_options.coefficient_step = step;
        regular_options.prediction = prediction;
        regular_options.coarse_step_growth = growth;
        r.prediction = prediction;
        regular = buildRegularMesh(input, base, regular_options, &r.regular);
        std::vector<float> bounds_per_vertex(regular.positions.size());
        {
            detail::Vector<float> scratch;
            detail::computeErrorBounds(regular.topology.data(), regular.topology.size(),
                                       reinterpret_cast<const detail::Vec3*>(regular.positions.data()),
                                       bounds_per_vertex.data(), scratch);
        }
        r.seconds_regular = secondsSince(regular_start);
        progress(stage, 1.0);

        // Sections.
        const auto encode_start = Clock::now();
        const size_t levels = regular.levels.size();
        std::vector<std::vector<uint8_t>> sections(levels + 1);
        std::vector<bool> chunked(levels + 1, false);
        // The base, coarse first when refined later: its RMS distance to the input in grid steps.
        const double base_steps =
            r.regular.level_rms.empty() ? 0.0 : r.regular.level_rms[0] * r.diagonal / step;
        const uint32_t refinement =
            baseRefinementBits(options.base_refinement_bits, base_steps, position_bits);
        if (refinement == 0)
            detail::encodeBase(grid, regular.topology[0], position_bits, sections[0]);
        else
        {
            detail::BaseGrid coarse = grid;
            for (uint32_t& g : coarse.grid)
                g >>= refinement;
            std::vector<std::vector<uint8_t>> parts(2);
            detail::encodeBase(coarse, regular.topology[0], position_bits - refinement, parts[0]);
            detail::encodeBaseRefinement(grid.grid, refinement, parts[1]);
            sections[0] = chunkedSection(parts, {});
        }
        r.base_refinement_bits = refinement;
        detail::CodingState state;
        state.magnitude.assign(base.mesh.positions.size(), detail::CodingState::kUnknown);
        for (size_t j = 1; j <= levels; ++j)
        {
            const RegularLevel& level = regular.levels[j - 1];
            const detail::Level& coarse = regular.topology[j - 1];
            std::vector<detail::QuantizedCoefficient> q(level.coefficients.size());
            for (size_t i = 0; i < q.size(); ++i)
            {
                const Coefficient& c = level.coefficients[i];
                q[i].vector = c.kind == CoefficientKind::Vector;
                std::copy(c.quantized.begin(), c.quantized.end(), q[i].q);
            }
            // One stream first; a level large enough to pay for its directory is coded again in
            // chunks (the state before this level is the same: coding a level sets only its own).
            detail::Vector<uint32_t> order;
            detail::levelCodingOrder(coarse, state, options.ordered_levels, order);
            std::vector<std::vector<uint8_t>> chunks;
            std::vector<uint32_t> bytes_at;
            const uint32_t whole = uint32_t(q.size());
            detail::encodeLevel(coarse, q.data(), state, order.data(), &whole, 1, chunks, &bytes_at);
            const std::vector<uint32_t> ends = levelChunkEnds(bytes_at, chunks[0].size(), options);
            const uint32_t n = uint32_t(ends.size());
            if (n > 1)
                detail::encodeLevel(coarse, q.data(), state, order.data(), ends.data(), n, chunks);
            sections[j] = n > 1 ? chunkedSection(chunks, ends) : std::move(chunks[0]);
            chunked[j] = n > 1;
            progress("encode", double(j) / double(levels));
        }

        format::Header header{};
        std::memcpy(header.magic, format::kMagic, 4);
        header.version_major = format::kVersionMajor;
        header.version_minor = format::kVersionMinor;
        for (int k = 0; k < 3; ++k)
        {
            header.bounds_min[k] = bounds.min[k];
            header.bounds_max[k] = bounds.max[k];
        }
        header.position_step = step;
        header.coefficient_step = step;
        header.base_vertex_count = uint32_t(base.mesh.positions.size());
        header.base_triangle_count = uint32_t(base.mesh.triangleCount());
        header.base_edge_count = uint32_t(regular.topology[0].edges.size());
        header.input_vertex_count = uint32_t(std::min<size_t>(input.vertexCount(), UINT32_MAX));
        header.input_triangle_count = uint32_t(std::min<size_t>(input.triangleCount(), UINT32_MAX));
        header.level_count = uint8_t(levels);
        header.base_refinement_bits = uint8_t(refinement);
        header.position_bits = uint8_t(position_bits);
        header.flags = options.ordered_levels ? uint16_t(format::kFlagOrderedLevels) : uint16_t(0);
        if (regular_options.prediction == Prediction::Butterfly)
            header.flags |=
                uint16_t(format::kFlagButterfly | (regular_options.curves ? format::kFlagCurves : 0));
        for (size_t j = 1; j <= levels; ++j)
            if (chunked[j])
                header.chunked_levels |= uint16_t(1u << (j - 1));
        std::vector<uint8_t> step_codes;
        for (const RegularLevel& level : regular.levels)
            step_codes.push_back(level.step_code);
        if (std::any_of(step_codes.begin(), step_codes.end(), [](uint8_t c) { return c != 0; }))
            header.flags |= uint16_t(format::kFlagLevelSteps);
        else
            step_codes.clear(); // every level on coefficient_step: no codes, as in version 5.0

        std::vector<format::SectionEntry> table(levels + 1);
        const size_t table_bytes = format::tableBytes(uint32_t(levels), header.flags);
        uint64_t offset = sizeof(format::Header) + table_bytes;
        for (size_t s = 0; s < table.size(); ++s)
        {
            if (offset + sections[s].size() > UINT32_MAX)
                throw Error("the asset would be larger than the format's 4 GiB");
            table[s].offset = uint32_t(offset);
            table[s].size = uint32_t(sections[s].size());
            table[s].crc = detail::crc32(sections[s].data(), sections[s].size());
            offset += sections[s].size();
        }
        header.file_size = uint32_t(offset);
        std::vector<uint8_t> out(offset);
        std::memcpy(out.data() + sizeof(header), table.data(), table.size() * sizeof(format::SectionEntry));
        std::copy(step_codes.begin(), step_codes.end(),
                  out.begin() + long(sizeof(header) + table.size() * sizeof(format::SectionEntry)));
        header.table_crc = detail::crc32(out.data() + sizeof(header), table_bytes);
        header.header_crc = detail::crc32(&header, sizeof(header));
        std::memcpy(out.data(), &header, sizeof(header));
        for (size_t s = 0; s < table.size(); ++s)
            std::copy(sections[s].begin(), sections[s].end(), out.begin() + long(table[s].offset));
        r.seconds_encode = secondsSince(encode_start);

        r.base_vertices = header.base_vertex_count;
        r.base_triangles = header.base_triangle_count;
        r.levels = levels;
        r.finest_triangles = regular.topology.back().triangleCount();
        r.scalar_fraction = r.regular.scalarFraction();
        r.error_bound = bounds_per_vertex.empty()
                            ? 0.0
                            : double(*std::max_element(bounds_per_vertex.begin(), bounds_per_vertex.end()));
        r.coefficient_step = step;
        r.level_steps.clear();
        for (const RegularLevel& level : regular.levels)
            r.level_steps.push_back(double(level.step));
        for (const auto& s : sections)
            r.section_bytes.push_back(s.size());
        r.total_bytes = out.size();
        return out;
    };
    // Coarse steps (RegularMeshOptions::coarse_step_growth) pay where a shape's finer levels carry
    // detail of their own, and cost where they are smooth: there the coarse levels' rounding is the
    // larger part of what the finer levels code (fandisk: 5.7 % more bytes; the 1.1M-triangle
    // bunny, a subdivided bunny, 13.6 % and 0.3 dB). So a cook with them is checked against one
    // without, and kept only when it is about as large (1 %) and as close to the input (2 %, the
    // level check's sampling).
    auto levelsWith = [&](Prediction prediction, CookReport& r, RegularMesh& regular, const char* stage)
    {
        const CookReport before = r;
        std::vector<uint8_t> coarse =
            levelsOnce(prediction, options.regular.coarse_step_growth, r, regular, stage);
        r.coarse_steps = std::any_of(regular.levels.begin(), regular.levels.end(),
                                     [](const RegularLevel& l) { return l.step_code != 0; });
        if (!r.coarse_steps || options.always_coarse_steps)
            return coarse;
        CookReport one_r = before;
        RegularMesh one_regular;
        std::vector<uint8_t> one = levelsOnce(prediction, 1.0, one_r, one_regular, stage);
        // Nor where they would take the finest level past the fidelity target that one step meets
        // (the base would grow for it).
        const double coarse_rms = r.regular.level_rms.back(), one_rms = one_r.regular.level_rms.back();
        const double target = fidelityTarget(options);
        const bool keep = r.levels == one_r.levels && double(coarse.size()) <= 1.01 * double(one.size()) &&
                          coarse_rms <= 1.02 * one_rms && !(coarse_rms > target && one_rms <= target);
        r.coarse_steps = keep;
        r.one_step_bytes = one.size();
        one_r.coarse_steps = false;
        one_r.coarse_step_bytes = coarse.size();
        if (keep)
            return coarse;
        r = std::move(one_r);
        regular = std::move(one_regular);
        return one;
    };
    const char* stage = !options.smallest_prediction                          ? "regular mesh"
                        : options.regular.prediction == Prediction::Butterfly ? "regular mesh (butterfly)"
                                                                              : "regular mesh (midpoint)";
    RegularMesh regular;
    std::vector<uint8_t> out = levelsWith(options.regular.prediction, report, regular, stage);
    report.seconds_total = decimated.seconds + secondsSince(start);
    if (report_out)
        *report_out = std::move(report);
    if (regular_out)
        *regular_out = std::move(regular);
    return out;
}

// The input's side of the finest level's distance (the level check measured the regular mesh's):
// RMS over the diagonal, at area samples of the input, to the finest level's triangles.
double inputSideRms(const Mesh& input, const RegularMesh& regular, double diagonal)
{
    const Mesh finest = regular.mesh(regular.levels.size());
    DistanceOptions d;
    d.samples = 32768;
    d.sample_vertices = false;
    const SideDistance side = measureDistance(input, TriangleBvh(finest), d);
    return diagonal > 0.0 ? side.rms / diagonal : 0.0;
}

// The cook with options.regular.prediction, its base grown until the finest level follows the
// input (CookOptions::fidelity). `bases`, when given, keeps the base of each growth for a cook
// whose options differ only in the prediction (the decimation does not read it).
std::vector<uint8_t> cookGrowing(const Mesh& input, const CookOptions& options, CookReport* report_out,
                                 RegularMesh* regular_out, std::vector<Decimated>* bases = nullptr)
{
    const auto start = Clock::now();
    const double target = fidelityTarget(options);
    // Only a base given as a ratio of the input grows: one asked for by its count is kept.
    const bool grows = options.max_base_growths > 0 && options.decimate.target_triangles == 0 &&
                       options.decimate.target_ratio > 0.0;
    std::vector<uint8_t> best;
    CookReport best_report;
    RegularMesh best_regular;
    std::vector<CookReport::BaseTry> tries;
    // One cook, kept when it is the closest so far (a larger base that is no closer, or a shape no
    // base follows better, does not replace it); true when it is within the target.
    auto tryCook = [&](const CookOptions& attempt, Decimated decimated)
    {
        CookReport report;
        RegularMesh regular;
        std::vector<uint8_t> out = cookOnce(input, attempt, std::move(decimated), &report, &regular);
        report.regular_side_rms = report.regular.level_rms.empty() ? 0.0 : report.regular.level_rms.back();
        report.input_side_rms = inputSideRms(input, regular, report.diagonal);
        report.finest_rms = std::max(report.regular_side_rms, report.input_side_rms);
        CookReport::BaseTry t;
        t.base_ratio = attempt.decimate.target_ratio;
        t.base_triangles = report.base_triangles;
        t.levels = report.levels;
        t.bytes = out.size();
        t.regular_side_rms = report.regular_side_rms;
        t.input_side_rms = report.input_side_rms;
        tries.push_back(t);
        if (best.empty() || t.rms() < best_report.finest_rms)
        {
            best = std::move(out);
            best_report = std::move(report);
            if (regular_out)
                best_regular = std::move(regular);
        }
        return t.rms() <= target;
    };
    CookOptions attempt = options, closest = options;
    BaseMesh previous;
    Decimated closest_base; // the closest cook's base, for a level more
    bool within = false;
    for (int growth = 0;; ++growth)
    {
        Decimated decimated;
        if (bases && size_t(growth) < bases->size())
            decimated = (*bases)[size_t(growth)];
        else
        {
            decimated = decimateForCook(input, attempt);
            if (bases)
                bases->push_back(decimated);
        }
        // A decimation that stops short of its target (no vertex left that may go: the cow's stops at
        // 478 triangles for 1 % to 8 %) gives the base of the try before: that cook is known.
        if (growth > 0 && sameBase(decimated.base, previous))
        {
            CookReport::BaseTry t = tries.back();
            t.base_ratio = attempt.decimate.target_ratio;
            t.repeated = true;
            tries.push_back(t);
        }
        else
        {
            const double before = best_report.finest_rms;
            Decimated tried; // copies for the growths after this one, when there are any
            if (grows)
            {
                previous = decimated.base;
                tried = decimated;
            }
            within = tryCook(attempt, std::move(decimated));
            if (tries.size() == 1 || best_report.finest_rms < before)
            {
                closest = attempt;
                closest_base = std::move(tried);
            }
        }
        if (within || !grows || growth == options.max_base_growths || attempt.decimate.target_ratio >= 0.5)
            break;
        attempt.decimate.target_ratio = std::min(attempt.decimate.target_ratio * 2.0, 1.0);
        attempt.decimate.max_ratio_triangles *= 2;
        // No growth past the format's largest base.
        const double next = attempt.decimate.target_ratio * double(input.triangleCount());
        if (std::min(next, attempt.decimate.max_ratio_triangles > 0 ? double(attempt.decimate.max_ratio_triangles)
                                                                     : next) > double(format::kMaxBaseTriangles))
            break;
    }
    // No base followed the input with automatic levels, which stop at the input's triangle count:
    // the closest base with one level more (the cow at 1,858 base triangles: 72.5 dB with two
    // levels, 65.5 with one; the bull, couplingdown, the elephant alike).
    const size_t closest_levels = best_report.levels, closest_triangles = best_report.base_triangles;
    if (!within && grows && options.regular.levels <= 0 && closest_levels < format::kMaxLevels &&
        double(closest_triangles) * std::pow(4.0, double(closest_levels + 1)) <=
            double(options.regular.max_triangles))
    {
        closest.regular.levels = int(closest_levels + 1);
        tryCook(closest, std::move(closest_base));
        tries.back().level_more = true;
    }
    best_report.fidelity_target = target;
    best_report.base_tries = std::move(tries);
    best_report.seconds_total = secondsSince(start);
    best_report.seconds_checks = std::max(0.0, best_report.seconds_total - best_report.seconds_base -
                                                   best_report.seconds_regular - best_report.seconds_encode);
    if (report_out)
        *report_out = std::move(best_report);
    if (regular_out)
        *regular_out = std::move(best_regular);
    return best;
}

} // namespace

std::vector<uint8_t> cookAsset(const Mesh& input, const CookOptions& options, CookReport* report_out,
                               RegularMesh* regular_out)
{
    if (!(options.precision > 0.0) || options.precision > 0.5)
        throw Error("the precision must lie in (0, 0.5] of the diagonal");
    if (!options.smallest_prediction)
        return cookGrowing(input, options, report_out, regular_out);
    // Both predictions, each with its own growth (a base that one follows the other may not, and
    // the smaller asset may come from a larger base: homer's butterfly cook at 788 base triangles
    // is smaller than its midpoint cook at 394, the first within the target). Of the two within
    // the target the smaller, ties keeping the butterfly; if neither is, the closer.
    const auto start = Clock::now();
    CookOptions butterfly = options, midpoint = options;
    butterfly.regular.prediction = Prediction::Butterfly;
    midpoint.regular.prediction = Prediction::Midpoint;
    CookReport report, other_report;
    RegularMesh regular, other_regular;
    std::vector<Decimated> bases; // the same for both
    std::vector<uint8_t> out = cookGrowing(input, butterfly, &report, regular_out ? &regular : nullptr, &bases);
    std::vector<uint8_t> other =
        cookGrowing(input, midpoint, &other_report, regular_out ? &other_regular : nullptr, &bases);
    bases.clear();
    report.other_prediction_bytes = other.size();
    other_report.other_prediction_bytes = out.size();
    const bool within = report.finest_rms <= report.fidelity_target;
    const bool other_within = other_report.finest_rms <= other_report.fidelity_target;
    const bool take_other = within != other_within ? other_within
                            : within               ? other.size() < out.size()
                                                   : other_report.finest_rms < report.finest_rms;
    if (take_other)
    {
        out.swap(other);
        report = std::move(other_report);
        regular = std::move(other_regular);
    }
    report.seconds_total = secondsSince(start);
    report.seconds_checks = std::max(0.0, report.seconds_total - report.seconds_base - report.seconds_regular -
                                              report.seconds_encode);
    if (report_out)
        *report_out = std::move(report);
    if (regular_out)
        *regular_out = std::move(regular);
    return out;
}

} // namespace wavelod
