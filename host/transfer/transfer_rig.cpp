#include "host/transfer/transfer_rig.h"

#include <algorithm>
#include <chrono>
#include <map>

#include "cpu_reference/parallel.h"
#include "cpu_reference/transfer.h"
#include "kernels/transfer.h"
#include "kernels/tv_smooth.h"
#include "host/transfer/sequence.h"
#include "host/transfer/transfer_map.h"

namespace facexfer::transfer {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Smoothes `fields` in place in batches that fit one device buffer.
Status smooth_fields(const Mesh& target, const std::vector<int32_t>& fixed, std::vector<MatrixX3f>& fields,
                     const ref::TvSmoothOptions& options, const vk::Device* device, std::vector<double>& before,
                     std::vector<double>& after, const ProgressFn& progress) {
  before.clear();
  after.clear();
  if (fields.empty()) return ok_status();
  if (!device) {
    FX_ASSIGN_OR_RETURN(ref::TvSmoother s, ref::TvSmoother::create(target, fixed, options));
    // 16 fields at a time (one block of the reference's AVX-512 loops): each field is smoothed
    // on its own (cpu_reference/tv_smooth.h), so the bits are those of all fields at once
    // (TvSmoother.FieldsAreSmoothedIndependently), while the three packed copies a batch needs
    // (data, iterate, next iterate) take 23 MB instead of 81 MB for 57 shapes on 40k vertices,
    // and later batches reuse the first one's memory, where fresh memory is slow (about 12 us
    // per 4 KiB page on the 2-core VM of bench/README.md). There, 57 shapes on 40k vertices:
    // smoothing 0.70 -> 0.48 s.
    constexpr size_t kBatch = 16;
    std::vector<MatrixX3f> part;
    for (size_t first = 0; first < fields.size(); first += kBatch) {
      const size_t count = std::min(kBatch, fields.size() - first);
      part.resize(count);
      for (size_t k = 0; k < count; ++k) std::swap(part[k], fields[first + k]);
      Status st = s.set_fields(part);
      if (st.ok()) {
        const std::vector<double> e0 = s.energy();
        s.run(options.iterations);
        const std::vector<double> e1 = s.energy();
        s.fields_into(part);  // into the fields' own storage
        before.insert(before.end(), e0.begin(), e0.end());
        after.insert(after.end(), e1.begin(), e1.end());
      }
      for (size_t k = 0; k < count; ++k) std::swap(part[k], fields[first + k]);
      FX_RETURN_IF_ERROR(st);
      if (progress) progress("smoothing", first + count, fields.size());
    }
    return ok_status();
  }
  FX_ASSIGN_OR_RETURN(kernels::TvSmoother s, kernels::TvSmoother::create(*device, target, fixed, options));
  const uint64_t range = device->info().max_storage_buffer_range;
  const uint64_t per = static_cast<uint64_t>(target.num_vertices()) * 3 * sizeof(float);
  const uint64_t by_index = 0xffffffffull / (per / sizeof(float));  // the shader's 32-bit indices
  // The shader pads a batch to a multiple of 4 fields (kernels/tv_smooth.h): a batch that fills
  // the limit is a multiple of 4.
  const uint64_t limit = std::min<uint64_t>(range ? range / per : fields.size(), by_index);
  const size_t batch = std::max<size_t>(1, std::min<uint64_t>(fields.size(), limit >= 4 ? limit / 4 * 4 : limit));
  for (size_t first = 0; first < fields.size(); first += batch) {
    const size_t count = std::min(batch, fields.size() - first);
    std::vector<MatrixX3f> part(fields.begin() + first, fields.begin() + first + count);
    FX_RETURN_IF_ERROR(s.set_fields(part));
    FX_ASSIGN_OR_RETURN(auto e0, s.energy());
    FX_RETURN_IF_ERROR(s.run(options.iterations));
    FX_ASSIGN_OR_RETURN(auto e1, s.energy());
    FX_ASSIGN_OR_RETURN(auto out, s.fields());
    before.insert(before.end(), e0.begin(), e0.end());
    after.insert(after.end(), e1.begin(), e1.end());
    std::move(out.begin(), out.end(), fields.begin() + first);
    if (progress) progress("smoothing", first + count, fields.size());
  }
  return ok_status();
}
}  // namespace

Result<std::vector<size_t>> select_shapes(const Rig& source, const std::vector<std::string>& names) {
  std::vector<size_t> out;
  if (names.empty()) {
    for (size_t k = 0; k < source.num_shapes(); ++k) out.push_back(k);
    return out;
  }
  auto with_key = [&](const std::string& key) {
    std::vector<size_t> found;
    for (size_t k = 0; k < source.names.size(); ++k)
      if (shape_key(source.names[k]) == key) found.push_back(k);
    return found;
  };
  std::map<size_t, std::string> asked_as;  // shape -> the name that picked it
  for (const std::string& n : names) {
    std::vector<size_t> picked;
    if (auto it = std::find(source.names.begin(), source.names.end(), n); it != source.names.end()) {
      picked = {static_cast<size_t>(it - source.names.begin())};
    } else if (std::vector<size_t> by_key = with_key(shape_key(n)); by_key.size() == 1) {
      picked = by_key;  // another spelling of the name (ARKit's eyeBlinkLeft: eyeBlink_L)
    } else if (by_key.empty()) {
      // ARKit's browInnerUp and cheekPuff: a rig that has them as halves gives both.
      const std::vector<size_t> l = with_key(shape_key(n + "Left")), r = with_key(shape_key(n + "Right"));
      if (l.size() == 1 && r.size() == 1) picked = {l[0], r[0]};
    }
    if (picked.empty()) {
      std::string list;
      for (const auto& s : source.names) list += (list.empty() ? "" : ", ") + s;
      return error("the source rig has no shape '" + n + "' (it has: " + (list.empty() ? "none" : list) + ")");
    }
    for (size_t k : picked) {
      const auto [it, fresh] = asked_as.emplace(k, n);
      if (!fresh)
        return error("shape '" + source.names[k] + "' is asked for twice" +
                     (it->second == n ? std::string() : " (as '" + it->second + "' and '" + n + "')"));
      out.push_back(k);
    }
  }
  return out;
}

Weld source_seams(const Rig& source) {
  return weld_coincident(source.neutral, [&](int32_t a, int32_t b) {
    for (const MatrixX3f& d : source.deltas)
      if (d.row(a) != d.row(b)) return false;
    return true;
  });
}

Landmarks result_landmarks(const Mapping& mapping, const Landmarks& target_landmarks) {
  if (!target_landmarks.empty()) return target_landmarks;
  Landmarks l;
  l.points.resize(kNumLandmarks);
  std::vector<bool> have(kNumLandmarks, false);
  for (size_t k = 0; k < mapping.landmark_index.size(); ++k) {
    l.points[mapping.landmark_index[k]].vertex = mapping.landmark_target_vertex[k];
    have[mapping.landmark_index[k]] = true;
  }
  if (std::count(have.begin(), have.end(), true) != kNumLandmarks) return {};
  return l;
}

Result<FieldsResult> transfer_fields(const Mesh& source, const Landmarks& source_landmarks, const Mesh& target,
                                     const Mapping& mapping, const std::vector<MatrixX3f>& fields,
                                     const TransferOptions& options, const vk::Device* device,
                                     const ProgressFn& progress) {
  FX_RETURN_IF_ERROR(ref::validate_tv_options(options.smoothing));
  for (size_t s = 0; s < fields.size(); ++s)
    if (fields[s].rows() != source.num_vertices())
      return error("displacement field " + std::to_string(s) + " has " + std::to_string(fields[s].rows()) +
                   " rows, the source mesh " + std::to_string(source.num_vertices()) + " vertices");
  FieldsResult r;
  auto t0 = Clock::now();
  FX_ASSIGN_OR_RETURN(ref::TransferMap map, pack_transfer_map(mapping, source, source_landmarks));
  for (const auto* list : {&options.lid_fit.vertex, &options.lid_fit.shrink_vertex, &options.lid_fit.move_vertex})
    for (int32_t v : *list)
      if (v < 0 || v >= map.num_target_vertices())
        return error("the lid fit names target vertex " + std::to_string(v) + ", the target has " +
                     std::to_string(map.num_target_vertices()));
  for (const RigidParts::Part& p : options.rigid.parts)
    for (const auto* list : {&p.vertices, &p.anchors})
      for (int32_t v : *list)
        if (v < 0 || v >= map.num_target_vertices())
          return error("the rigid parts name target vertex " + std::to_string(v) + ", the target has " +
                       std::to_string(map.num_target_vertices()));
  r.pack_ms = ms_since(t0);
  if (progress) progress("transfer", 0, fields.size());
  t0 = Clock::now();
  if (device) {
    FX_ASSIGN_OR_RETURN(r.fields, kernels::transfer(*device, map, fields));
  } else {
    FX_RETURN_IF_ERROR(ref::validate_transfer_map(map, "transfer map"));
    r.fields = ref::transfer(map, fields);
  }
  const Landmarks& src_lm = mapping.source_landmarks.empty() ? source_landmarks : mapping.source_landmarks;
  add_lid_moves(options.lid_fit, source, src_lm, fields, r.fields);
  // Rigid parts before the tear fill, which leaves them alone: their anchors' motion is the
  // mapping's own, and a part has no edge to the rest of the mesh.
  apply_rigid_parts(options.rigid, target.V, r.fields);
  // Seam copies (transfer_map.h seam_weld): the tear fill and the smoothing follow the edges of
  // the welded mesh, and every copy ends with its vertex's field.
  const Weld weld = options.mapping.weld_seams ? seam_weld(target, mapping) : Weld{};
  const bool welded = weld.copies() > 0;
  const Mesh welded_target = welded ? weld.welded(target) : Mesh{};
  const Mesh& along = welded ? welded_target : target;  // the mesh whose edges are followed
  auto to_along = [&](int32_t v) { return welded ? weld.to_welded[size_t(v)] : v; };
  auto restrict_all = [&](std::vector<MatrixX3f>& f) {
    if (welded)
      for (MatrixX3f& x : f) x = weld.restrict(x);
  };
  auto expand_all = [&](std::vector<MatrixX3f>& f) {
    if (welded)
      for (MatrixX3f& x : f) x = weld.expand(x);
  };
  if (options.fill_tears) {
    const Csr neighbors = vertex_neighbors(along.F, along.num_vertices());
    const Mapping along_mapping = welded ? restrict_mapping(mapping, weld) : Mapping{};
    std::vector<int32_t> torn = torn_vertices(welded ? along_mapping : mapping, source, src_lm, along, neighbors,
                                              options.tear_fill);
    // The lid fit's vertices keep what the fit gave them, and the rigid parts their motion.
    std::vector<char> fitted(static_cast<size_t>(along.num_vertices()), 0);
    for (const auto* list : {&options.lid_fit.vertex, &options.lid_fit.move_vertex})
      for (int32_t v : *list) fitted[size_t(to_along(v))] = 1;
    for (const RigidParts::Part& p : options.rigid.parts)
      for (int32_t v : p.vertices) fitted[size_t(to_along(v))] = 1;
    std::erase_if(torn, [&](int32_t v) { return fitted[v] != 0; });
    restrict_all(r.fields);
    fill_torn(r.fields, torn, neighbors, options.tear_fill.iterations);
    expand_all(r.fields);
    r.torn_vertices = static_cast<int64_t>(torn.size());
  }
  if (options.lids_in_front && !options.target_eyes.empty())
    for (size_t s = 0; s < r.fields.size(); ++s)
      if (const int64_t n = keep_lids_in_front(options.target_eyes, target, options.source_eyes, source, fields[s],
                                               r.fields[s]);
          n > 0) {
        r.lid_vertices_moved += n;
        ++r.lid_shapes_moved;
      }
  // From here on the fields are of the welded vertices: every copy ends with its vertex's field
  // (the lid fit and the lids in front work vertex by vertex and may treat two copies apart).
  restrict_all(r.fields);
  if (options.keep_unsmoothed) {
    r.unsmoothed = r.fields;
    expand_all(r.unsmoothed);
  }
  r.transfer_ms = ms_since(t0);
  if (progress) progress("transfer", fields.size(), fields.size());
  if (options.smooth) {
    t0 = Clock::now();
    std::vector<int32_t> fixed;
    for (int32_t v : mapping.landmark_target_vertex) fixed.push_back(to_along(v));
    std::sort(fixed.begin(), fixed.end());
    fixed.erase(std::unique(fixed.begin(), fixed.end()), fixed.end());
    FX_RETURN_IF_ERROR(smooth_fields(along, fixed, r.fields, options.smoothing, device, r.energy_before,
                                     r.energy_after, progress));
    r.smooth_ms = ms_since(t0);
  }
  expand_all(r.fields);
  return r;
}

Result<TransferResult> transfer_rig_with_mapping(const Rig& source, const Rig& target, Mapping mapping,
                                                 const TransferOptions& options, const vk::Device* device,
                                                 const ProgressFn& progress, const std::string& mapping_name) {
  const auto t_all = Clock::now();
  FX_RETURN_IF_ERROR(validate_rig(source, "the source rig"));
  FX_RETURN_IF_ERROR(validate_mesh(target.neutral, "the target mesh"));
  FX_RETURN_IF_ERROR(validate_mapping(mapping, source.neutral, target.neutral, mapping_name));
  FX_ASSIGN_OR_RETURN(std::vector<size_t> picked, select_shapes(source, options.shapes));
  std::vector<MatrixX3f> deltas;
  deltas.reserve(picked.size());
  for (size_t k : picked) deltas.push_back(source.deltas[k]);

  TransferOptions topt = options;
  const Landmarks target_landmarks = result_landmarks(mapping, target.landmarks);
  const Landmarks& source_landmarks = mapping.source_landmarks.empty() ? source.landmarks : mapping.source_landmarks;
  // Seam copies (transfer_map.h seam_weld): the lid fit, the rigid parts and the eyes are found
  // on the welded mesh, whose edges they follow, and name every copy of their vertices (a rigid
  // fit's anchors one copy each, so that the fit does not depend on how the mesh is split).
  const Weld weld = options.mapping.weld_seams ? seam_weld(target.neutral, mapping) : Weld{};
  const bool welded = weld.copies() > 0;
  const Mesh welded_mesh = welded ? weld.welded(target.neutral) : Mesh{};
  const Mapping welded_mapping = welded ? restrict_mapping(mapping, weld) : Mapping{};
  Landmarks welded_landmarks = target_landmarks;
  if (welded)
    for (SurfacePoint& p : welded_landmarks.points)
      if (p.vertex >= 0) p.vertex = weld.to_welded[size_t(p.vertex)];
  const Mesh& tmesh = welded ? welded_mesh : target.neutral;
  const Mapping& tmap = welded ? welded_mapping : mapping;
  // A list of welded vertices as every copy of them: in the list's order (each entry's copies
  // ascending; a vertex listed twice, as the lid moves may list one near both eyes, twice), or
  // `ascending` (for the lists kept so); `from`, when given, receives for each the position in
  // `list` it stands for (to copy parallel arrays).
  const Csr copies_of = [&] {
    Csr c;
    if (!welded) return c;
    c.offsets.assign(weld.first.size() + 1, 0);
    for (int32_t w : weld.to_welded) ++c.offsets[size_t(w) + 1];
    for (size_t w = 0; w < weld.first.size(); ++w) c.offsets[w + 1] += c.offsets[w];
    c.items.resize(weld.to_welded.size());
    std::vector<int32_t> fill(c.offsets.begin(), c.offsets.end() - 1);
    for (size_t v = 0; v < weld.to_welded.size(); ++v) c.items[size_t(fill[size_t(weld.to_welded[v])]++)] = int32_t(v);
    return c;
  }();
  auto all_copies = [&](std::vector<int32_t>& list, std::vector<size_t>* from, bool ascending) {
    if (!welded) return;
    std::vector<std::pair<int32_t, size_t>> out;  // (copy, position in list)
    for (size_t i = 0; i < list.size(); ++i)
      for (int32_t j = copies_of.offsets[size_t(list[i])]; j < copies_of.offsets[size_t(list[i]) + 1]; ++j)
        out.emplace_back(copies_of.items[size_t(j)], i);
    if (ascending) std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    list.clear();
    if (from) from->clear();
    for (const auto& [v, i] : out) {
      list.push_back(v);
      if (from) from->push_back(i);
    }
  };
  auto pick = [](auto& values, const std::vector<size_t>& from) {
    std::remove_reference_t<decltype(values)> out;
    for (size_t i : from) out.push_back(values[i]);
    values = std::move(out);
  };
  if (options.fit_lids && options.lid_fit.empty() && !source_landmarks.empty() && !target_landmarks.empty()) {
    FX_ASSIGN_OR_RETURN(topt.lid_fit, fit_lids(source.neutral, source_landmarks, source.deltas, tmesh,
                                               welded_landmarks, tmap));
    if (welded) {
      LidFit& f = topt.lid_fit;
      std::vector<size_t> from;
      all_copies(f.vertex, &from, true);
      pick(f.factor, from);
      all_copies(f.shrink_vertex, &from, false);
      pick(f.shrink_eye, from);
      pick(f.shrink_outer, from);
      pick(f.shrink_outer_change, from);
      pick(f.shrink_inner_change, from);
      all_copies(f.move_vertex, &from, false);
      pick(f.move_eye, from);
      pick(f.move_weight, from);
      pick(f.move_outer, from);
    }
  }
  if (options.rigid_parts && options.rigid.empty()) {
    FX_ASSIGN_OR_RETURN(topt.rigid, find_rigid_parts(source.neutral, source_landmarks, source.deltas, tmesh,
                                                     welded_landmarks, tmap));
    for (RigidParts::Part& p : topt.rigid.parts) {
      all_copies(p.vertices, nullptr, true);
      if (welded)
        for (int32_t& v : p.anchors) v = weld.first[size_t(v)];
    }
  }
  // The eyes, for the lids (when kept in front) and the quality report.
  if ((options.lids_in_front || options.quality) && options.target_eyes.empty()) {
    find_eye_parts_of_both(source.neutral, source_landmarks, tmesh, welded_landmarks, &topt.source_eyes,
                           &topt.target_eyes);
    for (EyeParts::Eye& e : topt.target_eyes.eyes) {
      all_copies(e.vertices, nullptr, true);
      all_copies(e.lid, nullptr, true);
    }
  }
  FX_ASSIGN_OR_RETURN(FieldsResult f, transfer_fields(source.neutral, source.landmarks, target.neutral, mapping, deltas,
                                                      topt, device, progress));
  TransferResult r;
  r.lid_fit = topt.lid_fit;
  r.rigid = topt.rigid;
  r.source_eyes = topt.source_eyes;
  r.target_eyes = topt.target_eyes;
  r.torn_vertices = f.torn_vertices;
  r.lid_vertices_moved = f.lid_vertices_moved;
  r.lid_shapes_moved = f.lid_shapes_moved;
  r.device = device ? device->info().name : "CPU reference";
  r.timings.pack_ms = f.pack_ms;
  r.timings.transfer_ms = f.transfer_ms;
  r.timings.smooth_ms = f.smooth_ms;
  r.energy_before = std::move(f.energy_before);
  r.energy_after = std::move(f.energy_after);
  r.unsmoothed = std::move(f.unsmoothed);

  r.rig.neutral = target.neutral;
  r.rig.landmarks = target_landmarks;
  for (size_t i = 0; i < picked.size(); ++i) r.rig.names.push_back(source.names[picked[i]]);
  r.rig.deltas = std::move(f.fields);

  if (options.quality) {
    const auto t0 = Clock::now();
    const Landmarks& sl = mapping.source_landmarks.empty() ? source.landmarks : mapping.source_landmarks;
    QualityInputs in{&source.neutral, &sl, &r.rig.neutral, &r.rig.landmarks, 1.0};
    in.scale = displacement_scale(mapping);
    if (!topt.lid_fit.empty()) in.lid_fit = &topt.lid_fit;
    const std::vector<uint8_t> reached = reached_source_vertices(mapping, source.neutral, &topt.rigid);
    in.source_reached = &reached;
    const std::array<bool, 3> one_lip = lip_pairs_on_one_lip(r.rig.neutral, r.rig.landmarks);
    in.lips_on_one_lip = &one_lip;
    in.small_triangle_area = small_triangle_area(r.rig.neutral);
    in.source_eyes = &topt.source_eyes;
    in.target_eyes = &topt.target_eyes;
    // Shapes on the CPU reference's threads, each on its own (compute_quality only reads).
    r.quality.resize(picked.size());
    ref::parallel_for(static_cast<int64_t>(picked.size()), 1, [&](int64_t first, int64_t last) {
      for (int64_t i = first; i < last; ++i)
        r.quality[size_t(i)] = compute_quality(in, r.rig.names[size_t(i)], source.deltas[picked[size_t(i)]],
                                               r.rig.deltas[size_t(i)]);
    });
    if (progress) progress("quality", picked.size(), picked.size());
    r.timings.quality_ms = ms_since(t0);
  }
  r.mapping = std::move(mapping);
  r.timings.total_ms = ms_since(t_all);
  return r;
}

Result<TransferResult> transfer_rig(const Rig& source, const Rig& target, const TransferOptions& options,
                                    const vk::Device* device, const Mapping* precomputed, const ProgressFn& progress) {
  if (precomputed) return transfer_rig_with_mapping(source, target, *precomputed, options, device, progress);
  FX_RETURN_IF_ERROR(validate_rig(source, "the source rig"));
  // Unknown shape names fail before the (longer) mapping.
  FX_RETURN_IF_ERROR(select_shapes(source, options.shapes).status());
  if (source.landmarks.empty()) return error("the source rig has no landmarks: the mapping needs its 68 landmarks");
  if (target.landmarks.empty()) return error("the target mesh has no landmarks: the mapping needs its 68 landmarks");
  const auto t0 = Clock::now();
  if (progress) progress("mapping", 0, 1);
  mapping::MappingReport report;
  mapping::MappingOptions mo = options.mapping;
  if (mo.source_weld.to_welded.empty() && mo.weld_seams) mo.source_weld = source_seams(source);
  FX_ASSIGN_OR_RETURN(Mapping m, mapping::build_mapping(source.neutral, source.landmarks, target.neutral, target.landmarks,
                                                        mo, device, &report));
  const double mapping_ms = ms_since(t0);
  if (progress) progress("mapping", 1, 1);
  FX_ASSIGN_OR_RETURN(TransferResult r,
                      transfer_rig_with_mapping(source, target, std::move(m), options, device, progress));
  r.timings.mapping_ms = mapping_ms;
  r.timings.total_ms += mapping_ms;
  r.mapping_report = std::move(report);
  r.mapping_built = true;
  return r;
}

}  // namespace facexfer::transfer
