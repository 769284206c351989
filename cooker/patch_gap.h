// How far a vertex removal's new triangles can be from the old fan they replace: the term that
// makes the decimation's error bound a proven one (docs/decimation.md, "The error bound").
#pragma once

#include <glm/vec3.hpp>

#include <array>
#include <cstdint>

namespace wavelod
{

// One piece of a fan: a removed vertex, the ring vertices around it in winding order, and the new
// triangles that fill the hole over that part of the ring. The old triangles are
// (centre, chain[i], chain[i+1]) for i < count - 1, and (centre, chain[count-1], chain[0]) when
// the piece is closed (a vertex inside the surface, whose ring the new triangles fill). An open
// piece is closed by a straight edge from chain[count-1] to chain[0] instead: a boundary vertex's
// new boundary edge, or one side of a crease, whose new crease edge runs between the two ends.
struct FanPiece
{
    glm::vec3 centre{0.0f};
    const glm::vec3* chain = nullptr;
    int count = 0;
    bool closed = false;
    const std::array<uint8_t, 3>* triangles = nullptr; // new triangles, as chain indices
    int triangle_count = 0;
    const std::array<uint8_t, 2>* edges = nullptr; // the new triangles' edges inside the piece
    int edge_count = 0;                            // (an open piece's closing edge is not one)
};

// An upper bound of the two-sided Hausdorff distance between the piece's old triangles and its
// new ones (negative only for a malformed piece: indices out of range, too few vertices).
//
// Over a plane that both surfaces are graphs of, the vertical distance between them bounds the
// true distance both ways, and it is linear over each cell of the two triangulations' overlay,
// so its largest value is at an overlay vertex: the removed vertex, and the points where new
// edges cross the old spokes. An open piece differs from its closed hull by the triangle
// (chain[count-1], centre, chain[0]), whose distance to the closing edge or to the spokes is added.
// Where the surfaces fold over the plane tried (the sum of the triangles' vector areas), a coarser
// bound holds: each old triangle is within the centre's distance to its chain edge of that edge,
// each new triangle within its covering radius of its corners. `over_plane` (if given) says
// whether the first applied.
double patchGap(const FanPiece& piece, bool* over_plane = nullptr);

} // namespace wavelod
