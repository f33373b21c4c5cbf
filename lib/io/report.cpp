#include "io/report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text.h"
#include "io/bullseye.h"
#include "io/plot.h"

namespace proheart {

std::string format_fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}
namespace fs = std::filesystem;

namespace {

std::string fmt(double v, int decimals = 2) { return format_fixed(v, decimals); }

std::vector<double> to_ml(const std::vector<double>& v) {
  std::vector<double> o;
  for (double x : v) o.push_back(x / 1000.0);
  return o;
}

std::vector<double> scaled(const std::vector<double>& v, double s) {
  std::vector<double> o;
  for (double x : v) o.push_back(x * s);
  return o;
}

// Truth rotation at local z, piecewise linear through the truth's (z, rotation) levels.
double interp(const std::vector<std::pair<double, double>>& zr, double z) {
  // zr sorted by z, at least 2 points; linear extrapolation at the ends.
  std::size_t i = 0;
  while (i + 2 < zr.size() && z > zr[i + 1].first) ++i;
  const auto [z0, r0] = zr[i];
  const auto [z1, r1] = zr[i + 1];
  return r0 + (r1 - r0) * (z - z0) / (z1 - z0);
}

}  // namespace

void write_json_file(const nlohmann::json& j, const fs::path& path) { write_text_file(path, j.dump(2) + "\n"); }

void write_csv(const CsvTable& t, const fs::path& path) {
  PROHEART_REQUIRE(t.header.size() == t.columns.size(), path.string(), "csv",
                   t.header.size() << " header names for " << t.columns.size() << " columns");
  const std::size_t n = t.columns.empty() ? 0 : t.columns[0].size();
  for (std::size_t c = 0; c < t.columns.size(); ++c)
    PROHEART_REQUIRE(t.columns[c].size() == n, path.string(), "csv",
                     "column \"" << t.header[c] << "\" has " << t.columns[c].size() << " rows, expected " << n);
  std::ostringstream s;
  for (std::size_t c = 0; c < t.header.size(); ++c) s << (c ? "," : "") << t.header[c];
  s << "\n";
  char b[64];
  for (std::size_t r = 0; r < n; ++r) {
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      if (c) s << ",";
      const double v = t.columns[c][r];
      if (std::isfinite(v)) {
        std::snprintf(b, sizeof b, "%.10g", v);
        s << b;
      }
    }
    s << "\n";
  }
  write_text_file(path, s.str());
}

void write_html_report(const HtmlReport& r, const fs::path& path) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << xml_escape(r.title)
    << "</title>\n<style>\n"
       "body{font-family:Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;color:#222;line-height:1.4}\n"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 10px;text-align:left}\n"
       "th{background:#f2f2f2}td.num{text-align:right;font-variant-numeric:tabular-nums}\n"
       "figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{color:#555;font-size:0.95em}\n"
       ".grid{display:flex;flex-wrap:wrap;gap:0 2%}.grid figure{flex:0 0 49%;margin:0.8em 0}\n"
       "</style>\n</head>\n<body>\n<h1>"
    << xml_escape(r.title) << "</h1>\n";
  if (!r.inputs.empty()) {
    h << "<table>\n";
    for (const auto& [k, v] : r.inputs) h << "<tr><th>" << xml_escape(k) << "</th><td>" << xml_escape(v) << "</td></tr>\n";
    h << "</table>\n";
  }
  bool truth = false;
  for (const auto& row : r.rows) truth = truth || !row.truth.empty();
  h << "<h2>Summary</h2>\n<table>\n<tr><th>Measure</th><th>Value</th><th>Unit</th>";
  if (truth) h << "<th>Truth</th><th>Error</th>";
  h << "</tr>\n";
  for (const auto& row : r.rows) {
    h << "<tr><td>" << xml_escape(row.name) << "</td><td class=\"num\">" << xml_escape(row.value) << "</td><td>"
      << xml_escape(row.unit) << "</td>";
    if (truth)
      h << "<td class=\"num\">" << xml_escape(row.truth) << "</td><td class=\"num\">" << xml_escape(row.error)
        << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n";
  if (!r.conventions.empty()) {
    h << "<h2>Conventions</h2>\n<ul>\n";
    for (const auto& c : r.conventions) h << "<li>" << xml_escape(c) << "</li>\n";
    h << "</ul>\n";
  }
  if (!r.figures.empty()) h << "<h2>Figures</h2>\n";
  for (const auto& f : r.figures)
    h << "<figure><img src=\"" << xml_escape(f.file) << "\" alt=\"" << xml_escape(f.caption)
      << "\"><figcaption>" << xml_escape(f.caption) << "</figcaption></figure>\n";
  for (const auto& sec : r.sections) {
    h << "<h2>" << xml_escape(sec.heading) << "</h2>\n";
    if (!sec.text.empty()) h << "<p>" << xml_escape(sec.text) << "</p>\n";
    if (!sec.figures.empty()) {
      h << "<div class=\"grid\">\n";
      for (const auto& f : sec.figures)
        h << "<figure><img src=\"" << xml_escape(f.file) << "\" alt=\"" << xml_escape(f.caption)
          << "\"><figcaption>" << xml_escape(f.caption) << "</figcaption></figure>\n";
      h << "</div>\n";
    }
    for (const auto& t : sec.tables) {
      h << "<table>\n<tr>";
      for (const auto& c : t.header) h << "<th>" << xml_escape(c) << "</th>";
      h << "</tr>\n";
      for (const auto& row : t.rows) {
        h << "<tr>";
        for (std::size_t c = 0; c < row.size(); ++c)
          h << (c == 0 ? "<td>" : "<td class=\"num\">") << xml_escape(row[c]) << "</td>";
        h << "</tr>\n";
      }
      h << "</table>\n";
      if (!t.caption.empty()) h << "<p class=\"caption\">" << xml_escape(t.caption) << "</p>\n";
    }
  }
  if (!r.notes.empty()) {
    h << "<h2>Notes</h2>\n<ul>\n";
    for (const auto& n : r.notes) h << "<li>" << xml_escape(n) << "</li>\n";
    h << "</ul>\n";
  }
  if (!r.data_files.empty()) {
    h << "<h2>Data</h2>\n<ul>\n";
    for (const auto& d : r.data_files) h << "<li><a href=\"" << xml_escape(d) << "\">" << xml_escape(d) << "</a></li>\n";
    h << "</ul>\n";
  }
  h << "</body>\n</html>\n";
  write_text_file(path, h.str());
}

TruthComparison compare_with_phantom_truth(const MotionAnalysis& a, const nlohmann::json& truth,
                                           const std::string& file) {
  auto need = [&](const nlohmann::json& j, const std::string& key, const std::string& where) -> const nlohmann::json& {
    PROHEART_REQUIRE(j.is_object() && j.contains(key), file, where + key, "missing in the truth JSON");
    return j.at(key);
  };
  TruthComparison out;
  try {
    const auto& frames = need(truth, "frames", "");
    PROHEART_REQUIRE(frames.is_array(), file, "frames", "expected an array");
    const auto& geo = need(truth, "geometry", "");
    const auto c = need(geo, "center_mm", "geometry/").get<std::vector<double>>();
    const auto e = need(geo, "long_axis", "geometry/").get<std::vector<double>>();
    PROHEART_REQUIRE(c.size() == 3 && e.size() == 3, file, "geometry", "center_mm and long_axis must be 3-vectors");
    const Vec3 centre(c[0], c[1], c[2]);
    const Vec3 apex_to_base = Vec3(e[0], e[1], e[2]).normalized();
    const auto& lz = need(geo, "levels_ed_local_z_mm", "geometry/");
    std::vector<std::pair<std::string, double>> levels;
    for (const char* n : {"apex", "equator", "base"}) levels.emplace_back(n, need(lz, n, "geometry/levels_ed_local_z_mm/").get<double>());
    // Truth per analysis frame, matched by time within 1 us: a NIfTI stores its frame interval
    // in float32 (1000/6 ms comes back 166.66667175 ms), far below any frame interval.
    const std::size_t T = a.times_ms.size();
    std::vector<const nlohmann::json*> tf(T, nullptr);
    for (const auto& f : frames) {
      const double t = need(f, "time_ms", "frames[]/").get<double>();
      for (std::size_t k = 0; k < T; ++k)
        if (std::abs(t - a.times_ms[k]) < 1e-3) tf[k] = &f;
    }
    for (std::size_t k = 0; k < T; ++k)
      PROHEART_REQUIRE(tf[k], file, "frames", "no truth frame at t = " << a.times_ms[k] << " ms (frame " << k << " of the series)");
    auto add = [&](const std::string& key, const std::string& name, const std::string& unit, double m, double t,
                   int dec) {
      out.json[key] = {{"measured", m}, {"truth", t}, {"error", m - t}, {"unit", unit}};
      out.rows.push_back({name, fmt(m, dec), unit, fmt(t, dec), fmt(m - t, dec)});
    };
    // Volumes and EF over the same frames.
    std::vector<double> lv, rv;
    for (std::size_t k = 0; k < T; ++k) {
      lv.push_back(need(*tf[k], "lv_volume_ml", "frames[]/").get<double>());
      if (!a.rv_volume_mm3.empty()) rv.push_back(need(*tf[k], "rv_volume_ml", "frames[]/").get<double>());
    }
    const EjectionSummary tl = ejection_summary(scaled(lv, 1000.0));
    add("lv_edv_ml", "LV EDV", "ml", a.lv.edv_mm3 / 1000, tl.edv_mm3 / 1000, 2);
    add("lv_esv_ml", "LV ESV", "ml", a.lv.esv_mm3 / 1000, tl.esv_mm3 / 1000, 2);
    add("lv_ef_percent", "LV EF", "%", a.lv.ef_percent, tl.ef_percent, 2);
    double max_verr = 0;
    for (std::size_t k = 0; k < T; ++k) max_verr = std::max(max_verr, std::abs(a.lv_volume_mm3[k] / 1000 - lv[k]));
    out.json["lv_volume_max_abs_error_ml"] = max_verr;
    if (!rv.empty()) {
      const EjectionSummary tr = ejection_summary(scaled(rv, 1000.0));
      add("rv_edv_ml", "RV EDV", "ml", a.rv.edv_mm3 / 1000, tr.edv_mm3 / 1000, 2);
      add("rv_ef_percent", "RV EF", "%", a.rv.ef_percent, tr.ef_percent, 2);
    }
    // Rotation profile per frame, at the levels of the twist surface.
    const LevelCurves* lc = a.level_curves(a.twist_surface);
    PROHEART_ASSERT(lc, "no twist surface curves");
    std::array<double, 3> zl{};
    for (int l = 0; l < 3; ++l) {
      const Vec3 p = a.axis.base_point + lc->mean_axial_mm[static_cast<std::size_t>(l)] * a.axis.direction;
      zl[static_cast<std::size_t>(l)] = (p - centre).dot(apex_to_base);
    }
    std::vector<double> twist_truth(T);
    std::array<std::vector<double>, 3> rot_truth;
    for (std::size_t k = 0; k < T; ++k) {
      const auto& rj = need(*tf[k], "rotation_deg", "frames[]/");
      std::vector<std::pair<double, double>> zr;
      for (const auto& [n, z] : levels) zr.emplace_back(z, need(rj, n, "frames[]/rotation_deg/").get<double>());
      std::sort(zr.begin(), zr.end());
      for (int l = 0; l < 3; ++l) rot_truth[static_cast<std::size_t>(l)].push_back(interp(zr, zl[static_cast<std::size_t>(l)]));
      twist_truth[k] = rot_truth[2][k] - rot_truth[0][k];
    }
    const std::size_t es = static_cast<std::size_t>(a.es_frame);
    for (int l = 0; l < 3; ++l) {
      const auto& n = level_names()[static_cast<std::size_t>(l)];
      add("rotation_es_" + n + "_deg", "Rotation at ES, " + n + " (" + a.twist_surface + ")", "deg",
          lc->rotation_deg[static_cast<std::size_t>(l)][es], rot_truth[static_cast<std::size_t>(l)][es], 2);
    }
    std::size_t pk = 0;
    for (std::size_t k = 0; k < T; ++k)
      if (std::abs(twist_truth[k]) > std::abs(twist_truth[pk])) pk = k;
    add("peak_twist_deg", "Peak twist (" + a.twist_surface + ")", "deg", lc->peak_twist.value, twist_truth[pk], 2);
    out.json["rotation_truth_note"] =
        "truth rotation interpolated (piecewise linearly in the truth's ED local z levels) to the mean ED axial "
        "position of each measured level's points";
    out.json["level_local_z_mm"] = zl;
    out.json["rotation_truth_deg"] = {{"base", rot_truth[0]}, {"equator", rot_truth[1]}, {"apex", rot_truth[2]}};
    out.json["twist_truth_deg"] = twist_truth;
  } catch (const nlohmann::json::exception& ex) {
    throw InputError(file, "", std::string("unexpected truth JSON: ") + ex.what());
  }
  return out;
}

CsvTable truth_frames_table(const PhantomFrameComparison& c) {
  CsvTable t;
  t.header = {"frame", "time_ms"};
  for (const auto& s : c.surfaces)
    for (const char* q : {"_mean_mm", "_p95_mm", "_hausdorff_mm"}) t.header.push_back(s + q);
  for (const char* q : {"lv_dice", "lv_volume_model_ml", "lv_volume_truth_ml", "lv_volume_error_ml",
                        "lv_volume_error_percent"})
    t.header.emplace_back(q);
  t.columns.resize(t.header.size());
  for (const auto& f : c.frames) {
    std::size_t k = 0;
    t.columns[k++].push_back(f.frame);
    t.columns[k++].push_back(f.time_ms);
    for (const auto& s : c.surfaces) {
      const SurfaceFrameError* e = f.find(s);
      t.columns[k++].push_back(e ? e->d.mean_mm : std::nan(""));
      t.columns[k++].push_back(e ? e->d.p95_mm : std::nan(""));
      t.columns[k++].push_back(e ? e->d.hausdorff_mm : std::nan(""));
    }
    for (double v : {f.lv_dice, f.lv_volume_model_ml, f.lv_volume_truth_ml, f.lv_volume_error_ml,
                     f.lv_volume_error_percent})
      t.columns[k++].push_back(v);
  }
  return t;
}

std::vector<std::string> truth_headlines(const PhantomFrameComparison& c, const TruthComparison& cycle) {
  std::vector<std::string> out;
  char b[320];
  for (const auto& [name, k] : {std::pair{"ED", c.ed_frame}, {"ES", c.es_frame}}) {
    if (k < 0 || static_cast<std::size_t>(k) >= c.frames.size()) continue;
    const PhantomFrameError& f = c.frames[static_cast<std::size_t>(k)];
    const SurfaceFrameError* lv = f.find("lv_endo");
    std::snprintf(b, sizeof b,
                  "vs truth at %s (frame %d, %.1f ms): LV endo mean %.2f mm, Hausdorff %.2f mm (p95 %.2f); LV Dice "
                  "%.3f; LV volume %.2f ml (truth %.2f, error %+.2f ml, %+.1f %%)",
                  name, f.frame, f.time_ms, lv ? lv->d.mean_mm : std::nan(""), lv ? lv->d.hausdorff_mm : std::nan(""),
                  lv ? lv->d.p95_mm : std::nan(""), f.lv_dice, f.lv_volume_model_ml, f.lv_volume_truth_ml,
                  f.lv_volume_error_ml, f.lv_volume_error_percent);
    out.emplace_back(b);
  }
  auto error = [&](const char* key) {
    return cycle.json.contains(key) ? cycle.json[key]["error"].get<double>() : std::nan("");
  };
  std::snprintf(b, sizeof b, "vs truth over the cycle: EF error %+.2f points, peak twist error %+.2f deg",
                error("lv_ef_percent"), error("peak_twist_deg"));
  out.emplace_back(b);
  return out;
}

const std::vector<std::string>& bullseye_quantities() {
  static const std::vector<std::string> q = {"radial_strain", "circumferential_strain", "longitudinal_strain",
                                             "thickening", "time_to_peak"};
  return q;
}

nlohmann::json write_heart_report(const MotionAnalysis& a, const fs::path& dir, const HeartReportOptions& o) {
  nlohmann::json j = to_json(a);
  j["metadata"] = o.metadata;
  TruthComparison truth;
  if (o.truth) {
    truth = compare_with_phantom_truth(a, *o.truth, o.truth_file);
    j["truth_comparison"] = truth.json;
    j["truth_comparison"]["file"] = o.truth_file;
  }
  const std::vector<double>& t = a.times_ms;
  const double ted = t[static_cast<std::size_t>(a.ed_frame)], tes = t[static_cast<std::size_t>(a.es_frame)];
  const std::vector<PlotMarker> edes = {{ted, "ED", {110, 110, 110}}, {tes, "ES", {110, 110, 110}}};
  std::vector<std::string> data_files;
  std::vector<HtmlFigure> figs;
  static const Rgb kBlack{0, 0, 0}, kBlue{0, 114, 178}, kRed{213, 50, 30}, kGreen{0, 158, 115}, kGrey{120, 120, 120};
  const std::array<Rgb, 3> level_color{kBlack, kBlue, kRed};

  // Volumes.
  {
    CsvTable c{{"frame", "time_ms", "lv_volume_ml"}, {{}, t, to_ml(a.lv_volume_mm3)}};
    for (std::size_t k = 0; k < t.size(); ++k) c.columns[0].push_back(static_cast<double>(k));
    LinePlot p;
    p.title = "Cavity volumes";
    p.x_label = "Time (ms)";
    p.y_label = "Volume (ml)";
    p.series.push_back({"LV", t, to_ml(a.lv_volume_mm3), kRed, false, true});
    if (!a.rv_volume_mm3.empty()) {
      c.header.push_back("rv_volume_ml");
      c.columns.push_back(to_ml(a.rv_volume_mm3));
      p.series.push_back({"RV", t, to_ml(a.rv_volume_mm3), kBlue, true, true});
    }
    p.markers = edes;
    write_csv(c, dir / "volumes.csv");
    write_line_plot(p, dir / "volumes.png");
    data_files.push_back("volumes.csv");
    figs.push_back({"volumes.png", "LV and RV cavity volumes (endocardium closed at the base); ED = largest, ES = "
                                   "smallest LV volume. LV EF " + fmt(a.lv.ef_percent, 1) + " %."});
  }
  // Pressure-volume loops of a simulated cycle.
  if (o.cycle) {
    const nlohmann::json& c = *o.cycle;
    auto arr = [&](const std::string& key) {
      PROHEART_REQUIRE(c.contains(key) && c[key].is_array(), "series", "cycle." + key, "expected an array of numbers");
      std::vector<double> v;
      for (const auto& x : c[key]) {
        PROHEART_REQUIRE(x.is_number(), "series", "cycle." + key, "expected numbers");
        v.push_back(x.get<double>());
      }
      return v;
    };
    const std::vector<double> ct = arr("times_ms");
    PROHEART_REQUIRE(ct.size() >= 2, "series", "cycle.times_ms", "expected at least 2 steps");
    auto at = [&](const std::vector<double>& y, double time) {  // linear interpolation in the record
      auto it = std::lower_bound(ct.begin(), ct.end(), time);
      if (it == ct.begin()) return y.front();
      if (it == ct.end()) return y.back();
      const std::size_t k = static_cast<std::size_t>(it - ct.begin());
      const double w = (time - ct[k - 1]) / (ct[k] - ct[k - 1]);
      return (1 - w) * y[k - 1] + w * y[k];
    };
    CsvTable pv{{"time_ms"}, {t}};
    LinePlot p;
    p.title = "Pressure-volume loops";
    p.x_label = "Volume (ml)";
    p.y_label = "Cavity pressure (mmHg)";
    for (const char* side : {"lv", "rv"}) {
      const std::string sd = side;
      if (!c.contains(sd + "_pressure_mmHg")) continue;
      const std::vector<double> pc = arr(sd + "_pressure_mmHg"), vc = arr(sd + "_volume_mL");
      PROHEART_REQUIRE(pc.size() == ct.size() && vc.size() == ct.size(), "series", "cycle." + sd + "_pressure_mmHg",
                       "expected one value per step (" << ct.size() << ")");
      const std::vector<double>& vol = sd == "lv" ? a.lv_volume_mm3 : a.rv_volume_mm3;
      if (vol.empty()) continue;
      std::vector<double> pf;
      for (double time : t) pf.push_back(at(pc, time));
      pv.header.push_back(sd + "_volume_ml");
      pv.columns.push_back(to_ml(vol));
      pv.header.push_back(sd + "_pressure_mmHg");
      pv.columns.push_back(pf);
      const Rgb col = sd == "lv" ? kRed : kBlue;
      p.series.push_back({sd == "lv" ? "LV (report volume)" : "RV (report volume)", to_ml(vol), pf, col, false, true});
      p.series.push_back({sd == "lv" ? "LV (simulation, every step)" : "RV (simulation, every step)", vc, pc, col, true,
                          false});
    }
    if (!p.series.empty()) {
      write_csv(pv, dir / "pressure_volume.csv");
      write_line_plot(p, dir / "pv_loop.png");
      data_files.push_back("pressure_volume.csv");
      figs.push_back({"pv_loop.png", "Pressure-volume loops of the simulated cycle: the cycle's cavity pressure at "
                                     "each frame against the volume measured by this report (dots), and the "
                                     "simulation's own volume and pressure at every step (dashed)."});
    }
  }
  // Rotation and radial contraction.
  {
    CsvTable rot{{"time_ms"}, {t}}, rad{{"time_ms"}, {t}};
    for (const auto& l : a.levels) {
      for (int k = 0; k < 3; ++k) {
        const auto& n = level_names()[static_cast<std::size_t>(k)];
        rot.header.push_back(l.name + "_" + n + "_deg");
        rot.columns.push_back(l.rotation_deg[static_cast<std::size_t>(k)]);
        rad.header.push_back(l.name + "_" + n + "_percent");
        rad.columns.push_back(l.radial_pct[static_cast<std::size_t>(k)]);
      }
      rot.header.push_back(l.name + "_twist_deg");
      rot.columns.push_back(l.twist_deg);
      rot.header.push_back(l.name + "_torsion_deg_per_cm");
      rot.columns.push_back(scaled(l.torsion_deg_per_mm, 10.0));
    }
    write_csv(rot, dir / "rotation.csv");
    write_csv(rad, dir / "radial.csv");
    data_files.push_back("rotation.csv");
    data_files.push_back("radial.csv");
    const LevelCurves* tw = a.level_curves(a.twist_surface);
    LinePlot p;
    p.title = "Rotation about the LV long axis (" + a.twist_surface + ")";
    p.x_label = "Time (ms)";
    p.y_label = "Rotation (deg, CCW seen from apex > 0)";
    p.zero_line = true;
    for (int k = 0; k < 3; ++k)
      p.series.push_back({level_names()[static_cast<std::size_t>(k)], t, tw->rotation_deg[static_cast<std::size_t>(k)],
                          level_color[static_cast<std::size_t>(k)], k == 1, true});
    p.series.push_back({"twist (apex - base)", t, tw->twist_deg, kGrey, true, false});
    p.markers = edes;
    write_line_plot(p, dir / "rotation.png");
    figs.push_back({"rotation.png", "Mean rotation of the " + a.twist_surface +
                                        " points at base, equator and apex relative to ED (as the seed's fig. 9); "
                                        "peak twist " + fmt(tw->peak_twist.value, 2) + " deg at " +
                                        fmt(tw->peak_twist.time_ms, 0) + " ms."});
    const LevelCurves* rc = a.level_curves(a.radial_surface);
    LinePlot q;
    q.title = "Radial contraction (" + a.radial_surface + ")";
    q.x_label = "Time (ms)";
    q.y_label = "Radial contraction (%, inward > 0)";
    q.zero_line = true;
    for (int k = 0; k < 3; ++k)
      q.series.push_back({level_names()[static_cast<std::size_t>(k)], t, rc->radial_pct[static_cast<std::size_t>(k)],
                          level_color[static_cast<std::size_t>(k)], k == 1, true});
    q.markers = edes;
    write_line_plot(q, dir / "radial.png");
    figs.push_back({"radial.png", "Mean radial contraction 100 (r_ED - r)/r_ED of the " + a.radial_surface +
                                      " points at base, equator and apex (as the seed's fig. 10)."});
  }
  // Thickness.
  if (!a.thickness_mm.empty()) {
    CsvTable c{{"time_ms"}, {t}};
    BarPlot b;
    b.title = "Wall thickness per " + std::string(a.thickness_by_aha ? "AHA segment" : "level");
    b.x_label = a.thickness_by_aha ? "AHA segment" : "Level";
    b.y_label = "Thickness (mm)";
    BarSeries sed{"ED (" + fmt(ted, 0) + " ms)", {}, kGrey}, ses{"ES (" + fmt(tes, 0) + " ms)", {}, kRed};
    for (const auto& g : a.thickness_mm) {
      c.header.push_back((a.thickness_by_aha ? "segment_" : "") + g.group + "_mm");
      c.columns.push_back(g.values);
      b.categories.push_back(g.group);
      sed.values.push_back(g.values[static_cast<std::size_t>(a.ed_frame)]);
      ses.values.push_back(g.values[static_cast<std::size_t>(a.es_frame)]);
    }
    b.series = {sed, ses};
    write_csv(c, dir / "thickness.csv");
    write_bar_plot(b, dir / "thickness.png");
    data_files.push_back("thickness.csv");
    figs.push_back({"thickness.png", "Mean wall thickness (distance from the outer wall to the LV endocardium) at ED "
                                     "and ES."});
  }
  // Strain.
  if (!a.strain[0].empty()) {
    static const char* comp[3] = {"radial", "circumferential", "longitudinal"};
    static const char* abbr[3] = {"Err", "Ecc", "Ell"};
    CsvTable c{{"time_ms"}, {t}};
    LinePlot p;
    p.title = "Global Green-Lagrange strain (relative to ED)";
    p.x_label = "Time (ms)";
    p.y_label = "Strain (%)";
    p.zero_line = true;
    p.markers = edes;
    const std::array<Rgb, 3> cc{kRed, kBlue, kGreen};
    BarPlot b;
    b.title = "Peak strain per AHA segment";
    b.x_label = "AHA segment";
    b.y_label = "Peak strain (%)";
    for (int k = 0; k < 3; ++k) {
      const auto& groups = a.strain[static_cast<std::size_t>(k)];
      for (const auto& g : groups) {
        c.header.push_back(std::string(comp[k]) + "_" + g.group);
        c.columns.push_back(g.values);
      }
      p.series.push_back({std::string(abbr[k]) + " " + comp[k], t, scaled(groups[0].values, 100.0),
                          cc[static_cast<std::size_t>(k)], k == 2, true});
      BarSeries bs{std::string(abbr[k]), {}, cc[static_cast<std::size_t>(k)]};
      for (std::size_t g = 1; g < a.strain[0].size(); ++g) {
        if (k == 0) b.categories.push_back(a.strain[0][g].group);
        double v = std::numeric_limits<double>::quiet_NaN();
        for (const auto& h : groups)
          if (h.group == a.strain[0][g].group) v = 100.0 * h.peak.value;
        bs.values.push_back(v);
      }
      b.series.push_back(bs);
    }
    write_csv(c, dir / "strain.csv");
    write_line_plot(p, dir / "strain.png");
    data_files.push_back("strain.csv");
    figs.push_back({"strain.png", "ED-volume-weighted mean strain of the LV tets along the radial, circumferential "
                                  "and longitudinal directions of the long axis."});
    if (!b.categories.empty()) {
      write_bar_plot(b, dir / "strain_segments.png");
      figs.push_back({"strain_segments.png", "Peak (largest absolute) strain per AHA segment."});
    }
  }
  // AHA bull's-eye plots of the per-segment peaks.
  std::vector<HtmlSection> sections;
  std::vector<std::string> notes = a.notes;
  const AhaSegmentPeaks sp = aha_segment_peaks(a);
  if (sp.any()) {
    auto finite = [](const AhaSegmentPeaks::PerSegment& v) {
      return std::any_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
    };
    auto times100 = [](AhaSegmentPeaks::PerSegment v) {
      for (double& x : v) x *= 100.0;
      return v;
    };
    static const char* comp[3] = {"radial", "circumferential", "longitudinal"};
    static const char* sym[3] = {"E_rr", "E_cc", "E_ll"};
    static const char* extreme[3] = {"maximum", "minimum", "minimum"};
    const std::string t0 = fmt(t.front(), 0);
    HtmlSection sec;
    sec.heading = "AHA 17-segment bull's-eye plots";
    sec.text = "Per AHA segment (Cerqueira et al. 2002), drawn as seen from the apex: basal segments 1-6 on the "
               "outer ring, mid 7-12, apical 13-16, the apex 17 in the centre; anterior at the top, septum on the "
               "left. Peak strain is the extreme of the segment's mean Green-Lagrange strain (relative to ED) in the "
               "physiological direction: maximum for radial, minimum for circumferential and longitudinal. "
               "Thickening is 100 (max h - h_ED)/h_ED of the segment's mean wall thickness. Times are from the first "
               "frame (t = " + t0 + " ms). Grey: no data (the model has no tets or outer-wall vertices there).";
    CsvTable csv{{"segment"}, {{}}};
    for (int n = 1; n <= AhaSegmentPeaks::kSegments; ++n) csv.columns[0].push_back(n);
    HtmlTable table;
    table.header = {"Segment"};
    std::vector<std::pair<std::string, AhaSegmentPeaks::PerSegment>> cols;  // HTML columns, rounded below
    auto plot = [&](const std::string& q, BullseyePlot p, const std::string& caption) {
      const std::string file = "bullseye_" + q + ".png";
      write_bullseye(p, dir / file);
      sec.figures.push_back({file, caption});
    };
    for (int c = 0; c < 3; ++c) {
      const auto& v = sp.strain[static_cast<std::size_t>(c)];
      if (!finite(v)) continue;
      const std::string cn = comp[c];
      csv.header.push_back("peak_" + cn + "_strain_percent");
      const AhaSegmentPeaks::PerSegment pct = times100(v);
      csv.columns.push_back({pct.begin(), pct.end()});
      csv.header.push_back("time_to_peak_" + cn + "_strain_ms");
      const auto& tv = sp.strain_time_ms[static_cast<std::size_t>(c)];
      csv.columns.push_back({tv.begin(), tv.end()});
      cols.emplace_back("Peak " + cn + " strain (%)", pct);
      BullseyePlot p;
      p.title = "Peak " + cn + " strain";
      p.subtitle = std::string(extreme[c]) + " of the segment's mean " + sym[c] + " (Green-Lagrange, relative to ED)";
      p.unit = cn + " strain (%)";
      p.values = pct;
      p.scale = BullseyeScale::diverging;
      p.decimals = 1;
      plot(cn + "_strain", p,
           "Peak " + cn + " strain per AHA segment (" + extreme[c] + " of the segment's mean " + sym[c] + ", %).");
    }
    if (finite(sp.thickening_percent)) {
      csv.header.insert(csv.header.end(), {"ed_thickness_mm", "peak_thickening_percent", "time_to_peak_thickening_ms"});
      csv.columns.push_back({sp.thickness_ed_mm.begin(), sp.thickness_ed_mm.end()});
      csv.columns.push_back({sp.thickening_percent.begin(), sp.thickening_percent.end()});
      csv.columns.push_back({sp.thickening_time_ms.begin(), sp.thickening_time_ms.end()});
      cols.emplace_back("ED thickness (mm)", sp.thickness_ed_mm);
      cols.emplace_back("Peak thickening (%)", sp.thickening_percent);
      double hi = 0;
      for (double x : sp.thickening_percent)
        if (std::isfinite(x)) hi = std::max(hi, x);
      BullseyePlot p;
      p.title = "Peak wall thickening";
      p.subtitle = "100 (max h - h_ED) / h_ED, h = the segment's mean wall thickness";
      p.unit = "thickening (%)";
      p.values = sp.thickening_percent;
      p.scale = BullseyeScale::sequential;
      p.vmin = 0;  // thickening >= 0 by definition (the maximum includes ED)
      p.vmax = nice_ticks(0, hi > 0 ? hi : 1, 5).back();
      p.decimals = 1;
      plot("thickening", p, "Peak wall thickening per AHA segment (%), from the ED wall thickness.");
    }
    const auto& ttp = sp.strain_time_ms[1];
    if (finite(ttp)) {
      cols.emplace_back("Time to peak circumferential strain (ms)", ttp);
      BullseyePlot p;
      p.title = "Time to peak circumferential strain";
      p.subtitle = "ms from the first frame (t = " + t0 + " ms) to the minimum of the segment's mean E_cc";
      p.unit = "time to peak (ms)";
      p.values = ttp;
      p.scale = BullseyeScale::sequential;
      p.decimals = 0;
      plot("time_to_peak", p,
           "Time to peak circumferential strain per AHA segment (ms from the first frame); its spread across "
           "segments is the mechanical dispersion.");
    }
    write_csv(csv, dir / "aha_segments.csv");
    data_files.push_back("aha_segments.csv");
    for (const auto& [name, v] : cols) table.header.push_back(name);
    for (int n = 1; n <= AhaSegmentPeaks::kSegments; ++n) {
      std::vector<std::string> row{std::to_string(n) + " " + aha_segment_name(n)};
      for (const auto& [name, v] : cols)
        row.push_back(fmt(v[static_cast<std::size_t>(n - 1)], name.find("(ms)") != std::string::npos ? 0 : 1));
      table.rows.push_back(row);
    }
    table.caption = "n/a: no data for that segment.";
    sec.tables.push_back(table);
    sections.push_back(sec);
  } else {
    notes.push_back("no AHA segment labels in the model (or no strain and no thickness): no per-segment peaks, no "
                    "bull's-eye plots");
    j["notes"] = notes;
  }
  // Summary rows.
  std::vector<SummaryRow> rows;
  auto row = [&](const std::string& name, double v, const std::string& unit, int dec) {
    rows.push_back({name, fmt(v, dec), unit, "", ""});
  };
  row("LV EDV", a.lv.edv_mm3 / 1000, "ml", 2);
  row("LV ESV", a.lv.esv_mm3 / 1000, "ml", 2);
  row("LV SV", a.lv.sv_mm3 / 1000, "ml", 2);
  row("LV EF", a.lv.ef_percent, "%", 2);
  if (!a.rv_volume_mm3.empty()) {
    row("RV EDV", a.rv.edv_mm3 / 1000, "ml", 2);
    row("RV ESV", a.rv.esv_mm3 / 1000, "ml", 2);
    row("RV EF", a.rv.ef_percent, "%", 2);
  }
  row("ED time", ted, "ms", 1);
  row("ES time", tes, "ms", 1);
  row("Base-apex length (ED)", a.axis.length_mm, "mm", 2);
  const LevelCurves* tw = a.level_curves(a.twist_surface);
  for (int k = 0; k < 3; ++k)
    row("Rotation at ES, " + level_names()[static_cast<std::size_t>(k)] + " (" + a.twist_surface + ")",
        tw->rotation_deg[static_cast<std::size_t>(k)][static_cast<std::size_t>(a.es_frame)], "deg", 2);
  row("Peak twist (" + a.twist_surface + ")", tw->peak_twist.value, "deg", 2);
  row("Time of peak twist", tw->peak_twist.time_ms, "ms", 1);
  row("Peak torsion", 10.0 * tw->peak_twist.value / a.axis.length_mm, "deg/cm", 3);
  const LevelCurves* rc = a.level_curves(a.radial_surface);
  for (int k = 0; k < 3; ++k)
    row("Radial contraction at ES, " + level_names()[static_cast<std::size_t>(k)] + " (" + a.radial_surface + ")",
        rc->radial_pct[static_cast<std::size_t>(k)][static_cast<std::size_t>(a.es_frame)], "%", 2);
  if (!a.strain[0].empty()) {
    static const char* names[3] = {"radial", "circumferential", "longitudinal"};
    for (int k = 0; k < 3; ++k) {
      const GroupCurve& g = a.strain[static_cast<std::size_t>(k)][0];
      row("Peak global " + std::string(names[k]) + " strain", 100.0 * g.peak.value, "%", 2);
      row("Time to peak " + std::string(names[k]) + " strain (from ED)", g.peak.time_to_peak_ms, "ms", 1);
    }
  }
  // Truth beside the values.
  for (const auto& tr : truth.rows) {
    bool merged = false;
    for (auto& r : rows)
      if (r.name == tr.name) {
        r.truth = tr.truth;
        r.error = tr.error;
        merged = true;
      }
    if (!merged) rows.push_back(tr);
  }
  // Per-frame comparison with the phantom's exact surfaces.
  if (o.truth_frames) {
    const PhantomFrameComparison& c = *o.truth_frames;
    j["truth_frames"] = to_json(c);
    j["truth_frames"]["file"] = o.truth_file;
    write_csv(truth_frames_table(c), dir / "truth_frames.csv");
    data_files.push_back("truth_frames.csv");
    std::vector<double> ft, dice;
    for (const auto& f : c.frames) {
      ft.push_back(f.time_ms);
      dice.push_back(f.lv_dice);
    }
    std::vector<PlotMarker> tm;
    if (!c.frames.empty())
      tm = {{c.frames[static_cast<std::size_t>(c.ed_frame)].time_ms, "ED (truth)", {110, 110, 110}},
            {c.frames[static_cast<std::size_t>(c.es_frame)].time_ms, "ES (truth)", {110, 110, 110}}};
    static const std::map<std::string, Rgb> surface_color = {{"lv_endo", kRed}, {"rv_endo", kBlue}, {"epi", kBlack}};
    LinePlot p;
    p.title = "Distance to the true surfaces";
    p.x_label = "Time (ms)";
    p.y_label = "Distance (mm)";
    for (const auto& s : c.surfaces) {
      std::vector<double> mean, p95;
      for (const auto& f : c.frames) {
        const SurfaceFrameError* e = f.find(s);
        mean.push_back(e ? e->d.mean_mm : std::nan(""));
        p95.push_back(e ? e->d.p95_mm : std::nan(""));
      }
      const Rgb col = surface_color.count(s) ? surface_color.at(s) : kGrey;
      p.series.push_back({s + " mean", ft, mean, col, false, true});
      p.series.push_back({s + " 95th percentile", ft, p95, col, true, false});
    }
    p.markers = tm;
    if (!c.surfaces.empty()) write_line_plot(p, dir / "truth_frames_distance.png");
    LinePlot q;
    q.title = "LV cavity overlap with the truth";
    q.x_label = "Time (ms)";
    q.y_label = "LV Dice";
    q.series.push_back({"LV Dice", ft, dice, kRed, false, true});
    q.markers = tm;
    write_line_plot(q, dir / "truth_frames_dice.png");
    HtmlSection sec;
    sec.heading = "Per-frame error against the phantom's exact surfaces";
    sec.text = "At each frame the model's surfaces, moved by that frame's displacement, against the phantom's exact "
               "surfaces at the frame time (rebuilt from the truth's parameters, meshed at " +
               fmt(c.params.truth_edge_mm, 2) + " mm, every vertex on the analytic surface). Distances (mm) are "
               "symmetric: mean of the two directed area-weighted means, the larger directed 95th percentile and "
               "maximum (Hausdorff), sampled every " + fmt(c.params.sample_spacing_mm, 2) +
               " mm. LV Dice: the model's LV cavity closed by its base against the true cavity, on columns of " +
               fmt(c.params.dice_grid_mm, 2) + " mm (exact along z). LV volume error = model - truth (analytic). ED "
               "and ES are the truth's (largest and smallest true LV volume).";
    if (!c.surfaces.empty())
      sec.figures.push_back({"truth_frames_distance.png", "Mean (solid) and 95th-percentile (dashed) distance of "
                                                          "each surface to the true one, per frame (the Hausdorff "
                                                          "distance, the single worst point, is in the table)."});
    sec.figures.push_back({"truth_frames_dice.png", "Dice of the model's LV cavity with the true LV cavity, per frame."});
    HtmlTable tb;
    tb.header = {"Frame", "Time (ms)"};
    for (const auto& s : c.surfaces) tb.header.push_back(s + " mean / p95 / Hausdorff (mm)");
    for (const char* hname : {"LV Dice", "LV volume (ml)", "truth (ml)", "error (ml)", "error (%)"}) tb.header.emplace_back(hname);
    for (const auto& f : c.frames) {
      std::string label = std::to_string(f.frame);
      if (f.frame == c.ed_frame) label += " (ED)";
      if (f.frame == c.es_frame) label += " (ES)";
      std::vector<std::string> r{label, fmt(f.time_ms, 1)};
      for (const auto& s : c.surfaces) {
        const SurfaceFrameError* e = f.find(s);
        r.push_back(e ? fmt(e->d.mean_mm, 2) + " / " + fmt(e->d.p95_mm, 2) + " / " + fmt(e->d.hausdorff_mm, 2) : "n/a");
      }
      for (const auto& [v, dec] : {std::pair{f.lv_dice, 3}, {f.lv_volume_model_ml, 2}, {f.lv_volume_truth_ml, 2},
                                   {f.lv_volume_error_ml, 2}, {f.lv_volume_error_percent, 1}})
        r.push_back(fmt(v, dec));
      tb.rows.push_back(r);
    }
    if (!c.skipped.empty()) {
      tb.caption = "Not compared (the phantom has no such surface):";
      for (const auto& s : c.skipped) tb.caption += " " + s;
      tb.caption += ".";
    }
    sec.tables.push_back(tb);
    sections.push_back(sec);
    if (!c.frames.empty()) {
      for (const auto& [name, k] : {std::pair{"ED", c.ed_frame}, {"ES", c.es_frame}}) {
        const PhantomFrameError& f = c.frames[static_cast<std::size_t>(k)];
        if (const SurfaceFrameError* lv = f.find("lv_endo")) {
          rows.push_back({std::string("LV endo mean distance to truth at ") + name, fmt(lv->d.mean_mm, 2), "mm", "", ""});
          rows.push_back({std::string("LV endo Hausdorff distance to truth at ") + name, fmt(lv->d.hausdorff_mm, 2), "mm", "", ""});
        }
        rows.push_back({std::string("LV Dice with truth at ") + name, fmt(f.lv_dice, 3), "", "", ""});
      }
    }
  }
  HtmlReport h;
  h.title = o.title;
  h.inputs = o.inputs;
  h.rows = rows;
  for (const auto& [k, v] : j["conventions"].items()) h.conventions.push_back(k + ": " + v.get<std::string>());
  h.figures = figs;
  h.sections = sections;
  h.sections.insert(h.sections.end(), o.extra_sections.begin(), o.extra_sections.end());
  for (const auto& [k, v] : o.extra_json.items()) j[k] = v;
  data_files.insert(data_files.begin(), "report.json");
  h.data_files = data_files;
  h.notes = notes;
  write_json_file(j, dir / "report.json");
  write_html_report(h, dir / "report.html");
  return j;
}

}  // namespace proheart
