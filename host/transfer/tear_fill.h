// Tear fill: where the mapping tears (neighbouring target vertices land far apart on the source),
// the transferred displacements are filled in from the vertices around instead.
//
// Why: points that the thin-plate carry leaves well off the source surface (under the jaw, at
// the temples) can have their closest source points on different surfaces, so two neighbours on
// the target take the motions of places centimetres apart. On the 40k face-only ground-truth
// target the triangles that flip in a transferred shape are such tears: their mapped source edges
// are 6x their target edges (median; 1.24x over all triangles) and their vertices lie 7 mm off the
// source (median normal offset; 1.5 mm over all). The truth flips 12 triangles in jawOpen, the
// closest point 248. Filling the torn vertices harmonically from the others removes most of these
// folds and lowers the error slightly (figures in host/transfer/transfer_rig.h, fill_tears).
//
// Not at the openings: across a closed mouth or eye a tear is right (the two lips or lids part),
// so vertices mapped near the source's lip or eye landmarks are never filled.
#pragma once

#include <cstdint>
#include <vector>

#include "host/mapping/mapping.h"
#include "host/mesh/adjacency.h"
#include "host/mesh/mesh.h"

namespace facexfer::transfer {

struct TearFillOptions {
  // An edge tears when its mapped source length over its target length exceeds `ratio` times
  // the median of that over all edges (the faces' scale, whatever their units).
  double ratio = 4.0;
  int rings = 1;             // the torn edges' vertices, grown by this many rings
  double lip_distance = 0.064;  // not within this x the source's eye-corner distance of a source
                                // eye or lip landmark (36-67): about 6 mm on ICT FaceKit
  int iterations = 30;       // Jacobi steps of the harmonic fill
};

// The target vertices to fill, ascending: the vertices of torn edges grown by `rings`, less those
// mapped near the source's lids and lips and the mapping's landmark vertices (which keep their
// landmark's displacement). Needs the 68 source landmarks (none given: no lip exclusion). Preconditions:
// `mapping` was built for `source` and `target`.
// `neighbors` = vertex_neighbors(target.F, #Vt), shared with fill_torn.
std::vector<int32_t> torn_vertices(const Mapping& mapping, const Mesh& source, const Landmarks& source_landmarks,
                                   const Mesh& target, const Csr& neighbors, const TearFillOptions& options = {});

// Fills `fields` (each #Vt x 3) at `torn`: `iterations` Jacobi steps of d_v = the mean of d over
// v's mesh neighbours (`neighbors` = vertex_neighbors(target.F, #Vt)), the other vertices held.
// A torn vertex with no neighbour keeps its value.
void fill_torn(std::vector<MatrixX3f>& fields, const std::vector<int32_t>& torn, const Csr& neighbors,
               int iterations);

}  // namespace facexfer::transfer
