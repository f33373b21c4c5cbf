#include "io/contour_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "core/error.h"
#include "io/contour_overlay.h"

namespace proheart {
namespace {

const char* surface_for(ContourKind kind) { return kind == ContourKind::endo ? "lv_endo" : "epi"; }

// Slice k's plane: a point (the centre of its pixel (0, 0)) and the unit normal of its in-plane axes.
std::pair<Vec3, Vec3> slice_plane(const ImageGeometry& g, int k) {
  const Vec3 p = g.index_to_world(Vec3(0, 0, k));
  const Vec3 n = g.affine.block<3, 1>(0, 0).cross(g.affine.block<3, 1>(0, 1)).normalized();
  return {p, n};
}

const Triangles& need_surface(const HeartModel& m, const char* name) {
  const auto it = m.surfaces.find(name);
  PROHEART_REQUIRE(it != m.surfaces.end() && it->second.rows() > 0, "model", std::string("surfaces/") + name,
                   "the model has no \"" << name << "\" surface to compare with the expert contours");
  return it->second;
}

}  // namespace

std::vector<int> series_frame_of_phase(const TimeSeries& series, int image_frames) {
  std::vector<int> of(static_cast<std::size_t>(std::max(image_frames, 0)), -1);
  const auto it = series.metadata.find("source_frames");
  const int n = static_cast<int>(series.times_ms.size());
  if (it != series.metadata.end() && it->is_array()) {
    PROHEART_REQUIRE(static_cast<int>(it->size()) == n, "series", "metadata/source_frames",
                     it->size() << " source frames for " << n << " series frames");
    for (int f = 0; f < n; ++f) {
      PROHEART_REQUIRE((*it)[static_cast<std::size_t>(f)].is_number_integer(), "series", "metadata/source_frames",
                       "not an integer: " << (*it)[static_cast<std::size_t>(f)].dump());
      const int s = (*it)[static_cast<std::size_t>(f)].get<int>();
      if (s >= 0 && s < image_frames && of[static_cast<std::size_t>(s)] < 0) of[static_cast<std::size_t>(s)] = f;
    }
  } else {
    for (int f = 0; f < std::min(n, image_frames); ++f) of[static_cast<std::size_t>(f)] = f;
  }
  return of;
}

Points moved_points(const TimeSeries& series, int frame) {
  if (series.displacement.empty()) return series.mesh.points;
  return series.mesh.points + series.displacement.at(static_cast<std::size_t>(frame));
}

ContourComparison compare_with_contours(const HeartModel& model, const TimeSeries& series, const ImageGeometry& grid,
                                        int image_frames, const std::vector<ExpertContour>& contours) {
  PROHEART_REQUIRE(series.mesh.point_count() == model.mesh.point_count(), "series", "mesh/points",
                   series.mesh.point_count() << " points, the model has " << model.mesh.point_count());
  const std::vector<int> frame_of = series_frame_of_phase(series, image_frames);
  ContourComparison out;
  std::map<std::pair<int, int>, PhaseContourSummary> phases;  // (kind, phase)
  std::map<int, Points> moved;                                // per series frame
  for (const ExpertContour& c : contours) {
    SliceContourResult r;
    r.kind = c.kind;
    r.slice = c.slice;
    r.phase = c.phase;
    r.file = c.file;
    r.series_frame = c.phase >= 0 && c.phase < image_frames ? frame_of[static_cast<std::size_t>(c.phase)] : -1;
    auto& s = phases[{static_cast<int>(c.kind), c.phase}];
    s.kind = c.kind;
    s.phase = c.phase;
    s.series_frame = r.series_frame;
    ++s.slices;
    if (r.series_frame >= 0) {
      auto mit = moved.find(r.series_frame);
      if (mit == moved.end()) mit = moved.emplace(r.series_frame, moved_points(series, r.series_frame)).first;
      const auto [p, n] = slice_plane(grid, c.slice);
      r.distance = contour_distance(section_by_plane(mit->second, need_surface(model, surface_for(c.kind)), p, n), c.world);
      if (r.distance.model_present) {
        ++s.slices_with_model;
        s.mean_mm += r.distance.mean_mm;
        s.max_hausdorff_mm = std::max(s.max_hausdorff_mm, r.distance.hausdorff_mm);
      }
    }
    out.slices.push_back(r);
  }
  for (auto& [key, s] : phases) {
    if (s.slices_with_model > 0) s.mean_mm /= s.slices_with_model;
    out.phases.push_back(s);
  }
  return out;
}

std::vector<Eigen::Vector2d> model_contour_pixels(const Points& moved, const Triangles& surface, const ImageGeometry& grid,
                                                  int slice) {
  const auto [p, n] = slice_plane(grid, slice);
  std::vector<Eigen::Vector2d> px;
  for (const auto& [a, b] : section_by_plane(moved, surface, p, n).segments)
    for (const Vec3& q : {a, b}) {
      const Vec3 ijk = grid.world_to_index(q);
      px.emplace_back(ijk.x(), ijk.y());
    }
  return px;
}

std::vector<std::filesystem::path> write_contour_overlays(const HeartModel& model, const TimeSeries& series,
                                                          const Sequence4& images,
                                                          const std::vector<ExpertContour>& contours,
                                                          const std::filesystem::path& dir) {
  PROHEART_REQUIRE(!images.frames.empty(), "images", "frames", "no image to draw the contours on");
  const ImageGeometry& g = images.frames.front().geometry();
  const int image_frames = static_cast<int>(images.size());
  const std::vector<int> frame_of = series_frame_of_phase(series, image_frames);
  std::map<int, std::set<int>> phases_of_slice;
  for (const auto& c : contours) phases_of_slice[c.slice].insert(c.phase);
  std::vector<std::filesystem::path> files;
  std::map<int, Points> moved;  // per series frame, computed once
  auto moved_at = [&](int f) -> const Points& {
    auto it = moved.find(f);
    if (it == moved.end()) it = moved.emplace(f, moved_points(series, f)).first;
    return it->second;
  };
  const Rgb expert_endo{0, 114, 178}, expert_epi{86, 180, 233}, model_endo{230, 159, 0}, model_epi{240, 228, 66};
  for (const auto& [slice, phases] : phases_of_slice) {
    std::vector<SliceOverlay> views;
    for (int phase : phases) {
      PROHEART_REQUIRE(phase >= 0 && phase < image_frames && slice >= 0 && slice < g.dims.z(), "contours", "phase",
                       "contour at slice " << slice << ", phase " << phase << " is outside the images");
      SliceOverlay o;
      o.columns = g.dims.x();
      o.rows = g.dims.y();
      const auto& img = images.frames[static_cast<std::size_t>(phase)];
      const std::size_t plane = static_cast<std::size_t>(o.columns) * static_cast<std::size_t>(o.rows);
      o.pixels.assign(img.data() + static_cast<std::size_t>(slice) * plane,
                      img.data() + static_cast<std::size_t>(slice + 1) * plane);
      const int f = frame_of[static_cast<std::size_t>(phase)];
      char title[128];
      std::snprintf(title, sizeof title, "slice %d, phase %d (%.0f ms)%s", slice, phase + 1, images.times_ms[static_cast<std::size_t>(phase)],
                    f < 0 ? ": no model frame" : "");
      o.title = title;
      for (const auto& c : contours) {
        if (c.slice != slice || c.phase != phase) continue;
        OverlayContour e;
        e.label = std::string("expert ") + contour_kind_name(c.kind);
        e.points = c.pixels;
        e.color = c.kind == ContourKind::endo ? expert_endo : expert_epi;
        o.contours.push_back(e);
        if (f < 0) continue;
        const auto it = model.surfaces.find(surface_for(c.kind));
        if (it == model.surfaces.end()) continue;
        OverlayContour m;
        m.label = std::string("model ") + it->first;
        m.points = model_contour_pixels(moved_at(f), it->second, g, slice);
        m.segments = true;
        m.closed = false;
        m.color = c.kind == ContourKind::endo ? model_endo : model_epi;
        o.contours.push_back(m);
      }
      views.push_back(std::move(o));
    }
    char name[64];
    std::snprintf(name, sizeof name, "contours_slice_%02d.png", slice);
    write_slice_overlays(views, dir / name);
    files.push_back(dir / name);
  }
  return files;
}

std::vector<ExpertVolumeRow> expert_volume_rows(const std::vector<ContouredPhase>& phases,
                                                const std::vector<double>& model_lv_volume_mm3,
                                                const std::vector<int>& frame_of) {
  std::vector<ExpertVolumeRow> rows;
  for (const auto& p : phases) {
    if (p.endo_slices.empty()) continue;
    ExpertVolumeRow r;
    r.phase = p.phase;
    r.expert_ml = p.cavity_ml;
    r.series_frame = p.phase >= 0 && p.phase < static_cast<int>(frame_of.size()) ? frame_of[static_cast<std::size_t>(p.phase)] : -1;
    r.model_ml = r.series_frame >= 0 && r.series_frame < static_cast<int>(model_lv_volume_mm3.size())
                     ? model_lv_volume_mm3[static_cast<std::size_t>(r.series_frame)] / 1000
                     : std::nan("");
    rows.push_back(r);
  }
  return rows;
}

HtmlSection contour_report_section(const ContourComparison& c, const std::vector<ExpertVolumeRow>& volumes,
                                   const std::vector<std::filesystem::path>& overlays) {
  HtmlSection sec;
  sec.heading = "Against the expert contours";
  sec.text = "The model's contour on each contoured image slice is its surface (lv_endo for an endocardial "
             "contour, epi for an epicardial one) cut by the slice's plane at that phase. Distance: the mean of the "
             "two directed mean distances between the model's contour and the expert's polygon (mm), and their "
             "largest (Hausdorff). The experts' volumes are slice summations of their contours (pixels inside x "
             "slice spacing); the model's is its closed LV cavity. Phases are numbered from 1 as the scanner's.";
  HtmlTable vt;
  vt.header = {"Phase", "Series frame", "Expert LV cavity (ml)", "Model LV cavity (ml)", "Difference (ml)"};
  for (const auto& r : volumes)
    vt.rows.push_back({std::to_string(r.phase + 1), std::to_string(r.series_frame), format_fixed(r.expert_ml, 1), format_fixed(r.model_ml, 1),
                       format_fixed(r.model_ml - r.expert_ml, 1)});
  vt.caption = "LV cavity volumes at the contoured phases.";
  sec.tables.push_back(vt);
  HtmlTable pt;
  pt.header = {"Contour", "Phase", "Slices", "Slices the model crosses", "Mean distance (mm)", "Largest Hausdorff (mm)"};
  for (const auto& p : c.phases)
    pt.rows.push_back({contour_kind_name(p.kind), std::to_string(p.phase + 1), std::to_string(p.slices),
                       std::to_string(p.slices_with_model), format_fixed(p.mean_mm, 2), format_fixed(p.max_hausdorff_mm, 2)});
  pt.caption = "Per phase: the mean over the slices the model's surface crosses.";
  sec.tables.push_back(pt);
  HtmlTable st;
  st.header = {"Contour", "Phase", "Slice", "Mean (mm)", "Model to expert (mm)", "Expert to model (mm)", "Hausdorff (mm)"};
  for (const auto& s : c.slices)
    st.rows.push_back({contour_kind_name(s.kind), std::to_string(s.phase + 1), std::to_string(s.slice),
                       s.distance.model_present ? format_fixed(s.distance.mean_mm, 2) : "no model contour",
                       format_fixed(s.distance.model_to_expert_mm, 2), format_fixed(s.distance.expert_to_model_mm, 2),
                       format_fixed(s.distance.hausdorff_mm, 2)});
  st.caption = "Per contoured slice.";
  sec.tables.push_back(st);
  for (const auto& f : overlays)
    sec.figures.push_back({f.filename().string(), "Slice " + f.stem().string().substr(std::string("contours_slice_").size()) +
                                                      " at the contoured phases: expert (blue) and model (orange) contours."});
  return sec;
}

nlohmann::json to_json(const ContourComparison& c) {
  nlohmann::json j;
  j["slices"] = nlohmann::json::array();
  for (const auto& s : c.slices)
    j["slices"].push_back({{"kind", contour_kind_name(s.kind)},
                           {"slice", s.slice},
                           {"phase", s.phase},
                           {"series_frame", s.series_frame},
                           {"file", s.file.filename().string()},
                           {"model_present", s.distance.model_present},
                           {"mean_mm", s.distance.mean_mm},
                           {"model_to_expert_mm", s.distance.model_to_expert_mm},
                           {"expert_to_model_mm", s.distance.expert_to_model_mm},
                           {"hausdorff_mm", s.distance.hausdorff_mm}});
  j["phases"] = nlohmann::json::array();
  for (const auto& p : c.phases)
    j["phases"].push_back({{"kind", contour_kind_name(p.kind)},
                           {"phase", p.phase},
                           {"series_frame", p.series_frame},
                           {"slices", p.slices},
                           {"slices_with_model", p.slices_with_model},
                           {"mean_mm", p.mean_mm},
                           {"max_hausdorff_mm", p.max_hausdorff_mm}});
  return j;
}

}  // namespace proheart
