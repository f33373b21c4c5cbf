#pragma once
// Reports: JSON (machine), CSV (curves), PNG (plots, io/plot.h) and one HTML page that shows them,
// generic pieces first, then the heart-function report of lib/analysis' MotionAnalysis.

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/motion_analysis.h"
#include "phantom/phantom_comparison.h"

namespace proheart {

/// Writes `j` (indented) atomically.
void write_json_file(const nlohmann::json& j, const std::filesystem::path& path);

/// Columns of equal length under a header row; non-finite values are written as empty cells.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;
};
/// Writes the table as CSV (comma-separated, '.' decimal, 10 significant digits), atomically.
/// Throws InputError (field "csv") if the header and columns disagree in number or length.
void write_csv(const CsvTable& table, const std::filesystem::path& path);

/// v with `decimals` digits after the point, "n/a" when it is not finite (the report's cells).
std::string format_fixed(double v, int decimals = 2);

/// One row of the HTML summary table; `truth` and `error` may be empty.
struct SummaryRow {
  std::string name, value, unit, truth, error;
};
struct HtmlFigure {
  std::string file;     ///< path relative to the HTML page
  std::string caption;
};
/// A table of text cells under a header row.
struct HtmlTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string caption;  ///< shown under the table, may be empty
};
/// A section after the figures: a heading, a paragraph, figures side by side, tables.
struct HtmlSection {
  std::string heading;
  std::string text;
  std::vector<HtmlFigure> figures;  ///< laid out two per row
  std::vector<HtmlTable> tables;
};
struct HtmlReport {
  std::string title;
  std::vector<std::pair<std::string, std::string>> inputs;  ///< (name, value) shown above the table
  std::vector<SummaryRow> rows;
  std::vector<std::string> conventions;
  std::vector<HtmlFigure> figures;
  std::vector<HtmlSection> sections;    ///< after the figures
  std::vector<std::string> data_files;  ///< links (relative paths)
  std::vector<std::string> notes;
};
/// Writes a self-contained HTML page (text HTML-escaped; images referenced, not embedded).
void write_html_report(const HtmlReport& report, const std::filesystem::path& path);

/// Comparison with the phantom's ground truth (lib/phantom's truth.json): per row, the measured
/// value, the truth and the error (measured - truth). Frames are matched by time (|dt| < 1e-6 ms);
/// the truth rotation of a level is the truth's per-frame rotation profile (given at the base,
/// equator and apex material levels, ED local z) interpolated linearly to the mean ED axial
/// position of the level's points (exact for the phantom, whose rotation is linear in z); twist
/// is the difference of those. Throws InputError naming `truth_file` and the key if the truth
/// lacks a field or its frames do not match the analysis' times.
struct TruthComparison {
  nlohmann::json json;            ///< {"lv_ef_percent": {"measured", "truth", "error"}, ...}
  std::vector<SummaryRow> rows;   ///< the same for the HTML table
};
TruthComparison compare_with_phantom_truth(const MotionAnalysis& a, const nlohmann::json& truth,
                                           const std::string& truth_file);

struct HeartReportOptions {
  std::string title = "proheart heart function report";
  std::vector<std::pair<std::string, std::string>> inputs;  ///< shown in the page (files, options)
  nlohmann::json metadata = nlohmann::json::object();         ///< stored in report.json ("metadata")
  const nlohmann::json* truth = nullptr;                      ///< phantom truth, or null
  std::string truth_file;
  /// The per-frame comparison with the phantom's exact surfaces (compare_with_phantom_frames),
  /// or null. With it the report writes truth_frames.csv, truth_frames_distance.png (mean and
  /// 95th percentile per surface) and truth_frames_dice.png, a section with the per-frame table
  /// (mean / p95 / Hausdorff, Dice, LV volumes), summary rows at the truth's ED and ES, and
  /// "truth_frames" in report.json.
  const PhantomFrameComparison* truth_frames = nullptr;
  /// A simulated cardiac cycle's per-step record (the series' metadata "cycle", written by
  /// simulate-heart: times_ms, lv/rv_volume_mL, lv/rv_pressure_mmHg), or null. With it the report
  /// adds the pressure-volume loops (pv_loop.png, pressure_volume.csv): the cycle's pressure at
  /// each frame against the volume measured here, beside the simulation's own per-step loop.
  const nlohmann::json* cycle = nullptr;
  /// Sections the caller adds after the page's own (e.g. the comparison with expert contours),
  /// and entries it adds to report.json.
  std::vector<HtmlSection> extra_sections;
  nlohmann::json extra_json = nlohmann::json::object();
};

/// The per-frame comparison as a CSV table: frame, time_ms, per compared surface
/// <surface>_mean_mm, <surface>_p95_mm, <surface>_hausdorff_mm, then lv_dice, lv_volume_model_ml,
/// lv_volume_truth_ml, lv_volume_error_ml, lv_volume_error_percent.
CsvTable truth_frames_table(const PhantomFrameComparison& c);

/// The lines heart-report prints with --truth: at the truth's ED and ES frames the LV
/// endocardium's mean and Hausdorff distance and the LV Dice; over the cycle the EF error
/// (points) and the peak twist error (deg) of `cycle` (compare_with_phantom_truth's).
std::vector<std::string> truth_headlines(const PhantomFrameComparison& frames, const TruthComparison& cycle);

/// The AHA bull's-eye plots write_heart_report draws (bullseye_<quantity>.png), in this order:
/// peak radial, circumferential and longitudinal strain, peak thickening, time to peak
/// circumferential strain.
const std::vector<std::string>& bullseye_quantities();

/// Writes into `dir` (which must exist): report.json (to_json(a) + metadata + truth
/// comparison), volumes.csv, rotation.csv, radial.csv, thickness.csv, strain.csv (when computed),
/// volumes.png, rotation.png, radial.png, thickness.png, strain.png, strain_segments.png (when
/// computed), pv_loop.png and pressure_volume.csv (with options.cycle), truth_frames.csv,
/// truth_frames_distance.png and truth_frames_dice.png (with options.truth_frames), with AHA labels the
/// per-segment peaks aha_segments.csv and the bull's-eye plots bullseye_<quantity>.png (those of
/// the quantities computed; segments the model lacks drawn as "no data"), report.html. Returns
/// the report JSON. InputError (field "cycle.<key>") for a cycle record of the wrong shape.
nlohmann::json write_heart_report(const MotionAnalysis& a, const std::filesystem::path& dir,
                                  const HeartReportOptions& options = {});

}  // namespace proheart
