// From the mapping stage's output (host/mapping/mapping.h) to the flat form the transfer kernel
// reads (cpu_reference/transfer.h), with the landmark rule applied.
#pragma once

#include "cpu_reference/transfer.h"
#include "host/mapping/mapping.h"
#include "host/mesh/weld.h"

namespace facexfer::transfer {

// Checks that `mapping` was made for these meshes: its vertex counts equal the source's and the
// target's, every per-vertex array has #Vt entries, triangle ids lie in the source's F, regions
// in region_maps, landmark entries in range. `what` names the mapping (a file) in messages.
Status validate_mapping(const Mapping& mapping, const Mesh& source, const Mesh& target, const std::string& what);

// The target's seam copies as the mapping sees them (host/mesh/weld.h): vertices at one
// position with the same entry (region, triangle, barycentrics, offset), as
// MappingOptions::weld_seams maps a seam's copies, weld; those it keeps apart (a cut's sides)
// map apart. The transfer stage follows the edges of the welded mesh (tear fill, smoothing,
// lid fit, rigid parts, eyes) and gives every copy its welded vertex's field.
Weld seam_weld(const Mesh& target, const Mapping& mapping);
// The mapping on the welded vertices (each its `first` copy's entry; landmark vertices welded).
Mapping restrict_mapping(const Mapping& mapping, const Weld& weld);

// The kernel's map: target vertex p reads the corners of source_triangle[p] with bary[p]
// through region_maps[region[p]]; a landmark target vertex (landmark_target_vertex[k]) instead
// reads source landmark landmark_index[k] (from mapping.source_landmarks, or `source_landmarks`
// when the mapping carries none): a vertex landmark v as corners (v, v, v) with weights
// (1, 0, 0), a surface landmark as its triangle's corners with its barycentrics. It keeps its
// own region's A_r. Precondition: validate_mapping ok.
Result<ref::TransferMap> pack_transfer_map(const Mapping& mapping, const Mesh& source, const Landmarks& source_landmarks);

}  // namespace facexfer::transfer
