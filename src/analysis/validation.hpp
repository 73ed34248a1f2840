#pragma once
// `weft validate`: the reference's validation cases, run and compared with the experiments, the
// experimental correlation (eq 2.1) and the reference's own simulations; report.md and plots.
//
// Suites (reference data in ../shared/reference/data):
//  * fsp: Table 4.4, the .22 cal FSP on 1, 2 and 4 layers of neat Style 706, a 5.08 cm wide strip
//    with two fixed edges 10.16 cm apart (fsp_paper_simulation.csv lists the speeds; experiments in
//    fsp_two_fixed_two_free.csv; correlation parameters in fsp_two_fixed_two_free_fit.csv). As in
//    the reference (section 4.9), weft is compared with the correlation at the simulated speeds.
//  * al_cylinder: Table 5.3, the 8.69 g aluminium cylinder on 1-4 layers of neat and STF Kevlar, a
//    10.16 cm wide strip clamped on two edges 20.32 cm apart (al_cylinder_two_clamped_two_free.csv);
//    compared with the experiment at the same speed. A case whose scenario weft does not accept
//    (case_available: the scenario parser's error) is recorded as "not available".
//
// Resolution (docs/analysis.md): every case runs the fabric at the reference's resolution
// (section 4.2: one particle per 2 l1 of yarn, two chains per yarn) on the full fixture; "coarse"
// only runs fewer FSP speeds and a shorter end time, "full" runs every speed of Table 4.4 to an end
// time past the reference's. Both stop a run once it is decided.
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/residual_velocity_fit.hpp"
#include "analysis/run_jobs.hpp"

namespace weft::analysis {

// ------------------------------------------------------------------------------------------
// Reference data
// ------------------------------------------------------------------------------------------

struct CorrelationParams {
  double v0_m_s = 0, alpha_m_s = 0, beta = 0, v50_m_s = 0;
};

struct PaperFspRow {  // fsp_paper_simulation.csv (Table 4.4)
  int layers = 0;
  double vi_m_s = 0, vr_correlation_m_s = 0, vr_paper_sim_m_s = 0;
};

struct AlCylinderRow {  // al_cylinder_two_clamped_two_free.csv (Table 5.3)
  std::string test, treatment;
  int layers = 0;
  double vi_m_s = 0, vr_exp_m_s = 0, vr_paper_sim_m_s = 0;
};

struct ReferenceData {
  std::string dir;
  std::vector<ImpactPoint> fsp_experiments;           // fsp_two_fixed_two_free.csv
  std::map<int, CorrelationParams> fsp_correlation;   // fsp_two_fixed_two_free_fit.csv
  std::vector<PaperFspRow> fsp_paper;                 // fsp_paper_simulation.csv
  std::vector<AlCylinderRow> al_cylinder;             // al_cylinder_two_clamped_two_free.csv
};

// $WEFT_REFERENCE_DATA if set, else WEFT_SOURCE_DIR/../shared/reference/data.
std::string default_reference_data_dir();

// Reads the four CSV files of `dir`; throws InputError naming the file and line.
ReferenceData load_reference_data(const std::string& dir);

// ------------------------------------------------------------------------------------------
// Cases
// ------------------------------------------------------------------------------------------

// Checkpoint interval of every validation run (us of simulated time).
inline constexpr double kValidationCheckpointUs = 10.0;
// How far a case still in contact is carried on at a time under --extend-until-us (a multiple of
// the checkpoint interval, so each resumed run ends on a checkpoint).
inline constexpr double kValidationExtendUs = 50.0;

struct ValidationResolution {
  std::string name;             // "coarse" | "full"
  bool all_fsp_speeds = false;  // coarse: 3 speeds per layer count (kCoarseFspSpeeds)
  double fsp_end_time_us = 0;
  double al_end_time_us = 0;
};
// coarse: FSP 1 layer 300, 200, 400; 2 layers 300, 250, 400; 4 layers 400, 350, 500 m/s; end
// time 100 us (FSP) and 160 us (al cylinder). full: all of Table 4.4, 150 us and 300 us.
ValidationResolution validation_resolution(const std::string& name);  // InputError if unknown

struct CaseFilter {
  std::vector<int> layers;          // empty = all
  std::vector<double> speeds_m_s;   // empty = all
  std::string treatment;            // "" = all
  int max_cases = 0;                // 0 = all (applied last, in case order)
  std::optional<double> end_time_us;  // overrides the resolution's end time
  // Scenario overrides (`--set table.key=value`) applied to every case: a sensitivity study, not
  // the default physics. The case's scenario is then the resolved scenario with them applied.
  std::vector<std::string> overrides;
};

struct ValidationCase {
  std::string suite;       // "fsp" | "al_cylinder"
  std::string id;          // e.g. "fsp_L1_v300", "al_neat_L2_v303"
  int layers = 0;
  std::string treatment = "neat";
  double vi_m_s = 0;
  std::string test;                  // experiment test number (al_cylinder)
  double vr_exp_m_s = NAN;           // measured, same speed (al_cylinder)
  double vr_correlation_m_s = NAN;   // eq 2.1 at vi with the table's parameters (fsp)
  double vr_correlation_table_m_s = NAN;  // as printed in Table 4.4 (fsp)
  double vr_paper_sim_m_s = NAN;     // the reference's own simulation
  double end_time_us = 0;
  std::string scenario_toml;         // the scenario weft runs

  // Result
  std::string status = "pending";    // pending | done | failed | not_available | reused
  std::string outcome;               // perforated | stopped | in_contact_at_end (done)
  double vr_weft_m_s = NAN;
  double wall_seconds = 0;
  double simulated_us = 0;
  long particles = 0, steps = 0, failed_particles = 0;
  int threads = 0;
  std::string run_dir, message;

  // The value compared against: correlation (fsp) or experiment (al_cylinder).
  double vr_target_m_s() const { return suite == "fsp" ? vr_correlation_m_s : vr_exp_m_s; }
  bool has_weft_result() const { return status == "done" || status == "reused"; }
  // Counted in the error table: a finished run that was decided (not still in contact).
  bool decided() const { return has_weft_result() && outcome != "in_contact_at_end"; }
};

// The cases of `suite` ("fsp", "al_cylinder" or "all") at `res`, filtered; each with its scenario.
std::vector<ValidationCase> validation_cases(const ReferenceData& data, const std::string& suite,
                                             const ValidationResolution& res, const CaseFilter& filter);

// Whether weft can run the case now: its scenario parses (else `why` gets the parser's message).
bool case_available(const ValidationCase& c, std::string* why = nullptr);

// Parses each case's scenario (an InputError makes the case "not_available" with the message),
// then runs the others as child processes of `exe` in OUT_DIR/<suite>/<id>/, `plan.jobs` at a time,
// and fills in the results. With `reuse`, a case whose folder already holds a complete
// summary.json made from the same scenario.toml is not run again.
void run_validation_cases(const std::string& exe, std::vector<ValidationCase>& cases, const std::string& out_dir,
                          const JobPlan& plan, bool reuse, bool quiet,
                          double extend_until_us = 0);

// ------------------------------------------------------------------------------------------
// Report
// ------------------------------------------------------------------------------------------

struct SuiteErrors {
  std::string suite;
  std::string versus;      // "correlation" | "experiment"
  int cases = 0;           // cases selected
  int run = 0;             // cases run (finished, reused or failed; not the unavailable ones)
  int decided = 0;         // cases in the mean (weft result decided and a comparison value)
  double weft_mae_m_s = NAN;        // mean |weft - target| over the decided cases
  double paper_mae_m_s = NAN;       // mean |reference sim - target| over the same cases
  double weft_vs_paper_mae_m_s = NAN;  // mean |weft - reference sim| over the same cases
  double paper_mae_all_m_s = NAN;   // mean |reference sim - target| over all of the suite's table
  int paper_all = 0;
};
std::vector<SuiteErrors> suite_errors(const ReferenceData& data, const std::vector<ValidationCase>& cases);

// Everything the plots need (validation/plot_validation.py reads it): per FSP layer count the
// experiments, the correlation curve (sampled by correlation_vr), the reference simulation and
// weft; per al_cylinder treatment the same against layers.
nlohmann::json plot_data(const ReferenceData& data, const std::vector<ValidationCase>& cases);

struct PlotResult {
  bool made = false;
  std::vector<std::string> files;  // PNG files written
  std::string message;             // why not, or the script's complaint
};
// Folder of plot_validation.py: $WEFT_VALIDATION_DIR, else WEFT_SOURCE_DIR/validation.
std::string validation_script_dir();
// A python interpreter that imports matplotlib: $WEFT_PYTHON, else python3 on PATH, else
// /usr/bin/python3 (Debian's python3-matplotlib lives there). "" if none.
std::string find_python_with_matplotlib();
// Writes `data` to OUT_DIR/plot_data.json and runs plot_validation.py on it (log: OUT_DIR/plots.log).
PlotResult make_plots(const nlohmann::json& data, const std::string& out_dir);

struct ReportInfo {
  std::string command;           // the command line, for the record
  std::vector<std::string> overrides;  // CaseFilter::overrides, stated in the report
  ValidationResolution resolution;
  std::string data_dir;
  double total_wall_seconds = 0;
  JobPlan plan;
  int cores = 0;
};
std::string report_markdown(const ReferenceData& data, const std::vector<ValidationCase>& cases,
                            const std::vector<SuiteErrors>& errors, const PlotResult& plots, const ReportInfo& info);

// Per-case results as JSON (written to OUT_DIR/validation.json).
nlohmann::json to_json(const ValidationCase& c);

}  // namespace weft::analysis
