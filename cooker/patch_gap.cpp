// The proven gap between a fan and its re-triangulation (patch_gap.h).
#include "patch_gap.h"

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include <algorithm>
#include <cmath>

namespace wavelod
{

namespace
{

double cross2(const glm::dvec2& a, const glm::dvec2& b)
{
    return a.x * b.y - a.y * b.x;
}

double distanceToSegment(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b)
{
    const glm::dvec3 d = b - a;
    const double len2 = glm::dot(d, d);
    const double t = len2 > 0.0 ? std::clamp(glm::dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + d * t));
}

// The coarse bound, for any piece: an old triangle (v, c_i, c_i+1) is within v's distance to its
// chain edge of that edge, which the new triangles have; a new triangle is within its covering
// radius (the circumradius if acute, else half its longest side) of its corners, which the old
// triangles have.
double coarseGap(const glm::dvec3* p, int n, const FanPiece& piece)
{
    double gap = 0.0;
    const glm::dvec3 origin(0.0);
    for (int i = 0; i < (piece.closed ? n : n - 1); ++i)
        gap = std::max(gap, distanceToSegment(origin, p[i], p[(i + 1) % n]));
    for (int t = 0; t < piece.triangle_count; ++t)
    {
        const auto& tri = piece.triangles[t];
        double side[3];
        for (int k = 0; k < 3; ++k)
            side[k] = glm::length(p[tri[(k + 1) % 3]] - p[tri[k]]);
        std::sort(side, side + 3);
        const double twice_area = glm::length(glm::cross(p[tri[1]] - p[tri[0]], p[tri[2]] - p[tri[0]]));
        const bool acute = side[0] * side[0] + side[1] * side[1] > side[2] * side[2] && twice_area > 0.0;
        gap = std::max(gap, acute ? side[0] * side[1] * side[2] / (2.0 * twice_area) : side[2] * 0.5);
    }
    return gap;
}

// The exact bound over a plane both surfaces are graphs of (see patch_gap.h); negative when they
// are not, over the plane tried.
double graphGap(const glm::dvec3* p, int n, const FanPiece& piece)
{
    const glm::dvec3 origin(0.0);
    // The plane: the old and the new triangles' vector areas together.
    const int old_count = piece.closed ? n : n - 1;
    glm::dvec3 normal(0.0);
    for (int i = 0; i < old_count; ++i)
        normal += glm::cross(p[i], p[(i + 1) % n]);
    for (int t = 0; t < piece.triangle_count; ++t)
    {
        const auto& tri = piece.triangles[t];
        normal += glm::cross(p[tri[1]] - p[tri[0]], p[tri[2]] - p[tri[0]]);
    }
    const double length = glm::length(normal);
    if (!(length > 0.0))
        return -1.0;
    normal /= length;
    const glm::dvec3 axis = std::fabs(normal.x) < 0.5 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    const glm::dvec3 u = glm::normalize(glm::cross(normal, axis));
    const glm::dvec3 w = glm::cross(normal, u);
    glm::dvec2 x[256];
    double h[256]; // heights over the plane through the removed vertex
    for (int i = 0; i < n; ++i)
    {
        x[i] = {glm::dot(p[i], u), glm::dot(p[i], w)};
        h[i] = glm::dot(p[i], normal);
    }

    // Both surfaces are graphs: every old triangle and every new one faces the normal, and the
    // old ones turn once around the removed vertex (less than a turn for an open piece). Each old
    // triangle turns by less than half a turn, so a step from below the line of the first spoke
    // to on or above it passes the first spoke's direction: the steps that do count the turns.
    int turns = 0;
    double side = 0.0; // of the current spoke, against the first one's line
    for (int i = 0; i < old_count; ++i)
    {
        const glm::dvec2 a = x[i], b = x[(i + 1) % n];
        if (!(cross2(a, b) > 0.0))
            return -1.0;
        const double next = cross2(x[0], b);
        turns += side < 0.0 && next >= 0.0;
        side = next;
    }
    if (turns != (piece.closed ? 1 : 0))
        return -1.0;
    for (int t = 0; t < piece.triangle_count; ++t)
    {
        const auto& tri = piece.triangles[t];
        if (!(cross2(x[tri[1]] - x[tri[0]], x[tri[2]] - x[tri[0]]) > 0.0))
            return -1.0;
    }

    // An open piece: its old triangles and the triangle T = (chain[n-1], centre, chain[0]) make a
    // closed fan when T faces the normal (the removed vertex lies inside the new patch's outline),
    // else the new triangles and T cover the old piece's outline. T's distance to the surface it
    // is not part of is added: in the first case, from the spokes to the ends (split at the foot
    // of the centre on the closing edge, each half is within the distance of the foot to the
    // nearer spoke); in the second, from the closing edge (largest at the centre).
    bool centre_inside = piece.closed;
    bool closing_edge_inside = false;
    double strip = 0.0;
    if (!piece.closed)
    {
        const glm::dvec3 a = p[n - 1], b = p[0];
        if (side < 0.0) // more than half a turn from the first spoke to the last
        {
            centre_inside = true;
            const glm::dvec3 d = b - a;
            const double len2 = glm::dot(d, d);
            const double s = len2 > 0.0 ? std::clamp(-glm::dot(a, d) / len2, 0.0, 1.0) : 0.0;
            const glm::dvec3 foot = a + d * s;
            strip = std::max(distanceToSegment(foot, origin, a), distanceToSegment(foot, origin, b));
        }
        else
        {
            // The new patch's outline must be simple: every inner chain vertex beyond the closing
            // edge, seen from the centre.
            for (int i = 1; i < n - 1; ++i)
                if (!(cross2(x[0] - x[n - 1], x[i] - x[n - 1]) > 0.0))
                    return -1.0;
            closing_edge_inside = true;
            strip = distanceToSegment(origin, a, b);
        }
    }

    double gap = 0.0;
    if (centre_inside)
    {
        // The new triangle over the removed vertex (on an edge, either: the heights agree).
        double best = -INFINITY, height = 0.0;
        for (int t = 0; t < piece.triangle_count; ++t)
        {
            const auto& tri = piece.triangles[t];
            const glm::dvec2 a = x[tri[0]], b = x[tri[1]], c = x[tri[2]];
            const double area = cross2(b - a, c - a);
            const double la = cross2(b, c) / area, lb = cross2(c, a) / area, lc = cross2(a, b) / area;
            const double smallest = std::min({la, lb, lc});
            if (smallest > best)
                best = smallest, height = la * h[tri[0]] + lb * h[tri[1]] + lc * h[tri[2]];
        }
        if (!(best > -1e-9))
            return -1.0;
        gap = std::fabs(height);
    }
    // Where a new edge from chain[a] to chain[b] crosses the spoke to chain[i].
    auto crossings = [&](int a, int b)
    {
        const glm::dvec2 d = x[b] - x[a];
        for (int i = 0; i < n; ++i)
        {
            if (i == a || i == b)
                continue;
            const double denom = cross2(x[i], d);
            if (denom == 0.0)
                continue; // parallel: a shared stretch ends at other overlay vertices
            const double along_spoke = cross2(x[a], d) / denom;
            const double along_edge = cross2(x[a], x[i]) / denom;
            if (along_spoke < 0.0 || along_spoke > 1.0 || along_edge < 0.0 || along_edge > 1.0)
                continue;
            gap = std::max(gap, std::fabs(along_spoke * h[i] - (h[a] + along_edge * (h[b] - h[a]))));
        }
    };
    for (int e = 0; e < piece.edge_count; ++e)
    {
        crossings(piece.edges[e][0], piece.edges[e][1]);
    }
    if (closing_edge_inside)
        crossings(n - 1, 0);
    return gap + strip;
}

} // namespace

double patchGap(const FanPiece& piece, bool* over_plane)
{
    if (over_plane)
        *over_plane = false;
    const int n = piece.count;
    if (n < 2 || n > 256 || (piece.closed && n < 3) || (n > 2) != (piece.triangle_count > 0))
        return -1.0;
    for (int t = 0; t < piece.triangle_count; ++t)
        for (int k = 0; k < 3; ++k)
            if (piece.triangles[t][k] >= n)
                return -1.0;
    for (int e = 0; e < piece.edge_count; ++e)
        if (piece.edges[e][0] >= n || piece.edges[e][1] >= n)
            return -1.0;
    const glm::dvec3 centre(piece.centre);
    glm::dvec3 p[256];
    double scale = 0.0; // the piece's size, for the rounding allowance
    for (int i = 0; i < n; ++i)
    {
        p[i] = glm::dvec3(piece.chain[i]) - centre;
        scale = std::max(scale, glm::length(p[i]));
    }
    double gap;
    if (n == 2)
        gap = distanceToSegment(glm::dvec3(0.0), p[0], p[1]); // one old triangle, and its edge
    else
    {
        // The coarse bound where the surfaces fold (over a plane it is rarely the smaller).
        gap = graphGap(p, n, piece);
        if (gap >= 0.0 && over_plane)
            *over_plane = true;
        if (gap < 0.0)
            gap = coarseGap(p, n, piece);
    }
    // Rounding: the arithmetic above is in double on float input.
    return gap * (1.0 + 1e-9) + 1e-12 * scale;
}

} // namespace wavelod
