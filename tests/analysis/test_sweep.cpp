// `weft sweep`: the table writer, the job runner and one real sweep on a tiny scenario.
#include "analysis/sweep.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "analysis/residual_velocity_fit.hpp"
#include "analysis/run_jobs.hpp"
#include "io/scenario.hpp"
#include "support/test_patch.hpp"

namespace wa = weft::analysis;
namespace fs = std::filesystem;

namespace {
fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("weft_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}
}  // namespace

TEST(Sweep, SpeedLabels) {
  EXPECT_EQ(wa::speed_label(300), "v_300");
  EXPECT_EQ(wa::speed_label(312.5), "v_312.5");
  EXPECT_EQ(wa::speed_label(99.999999999999), "v_100");
}

TEST(Sweep, PlanSplitsTheCoresBetweenJobs) {
  EXPECT_EQ(wa::plan_jobs(5, 2).jobs, 2);
  EXPECT_EQ(wa::plan_jobs(5, 2).threads, 1);
  EXPECT_EQ(wa::plan_jobs(1, 2).jobs, 1);
  EXPECT_EQ(wa::plan_jobs(1, 2).threads, 2);
  EXPECT_EQ(wa::plan_jobs(3, 16).threads, 5);
  EXPECT_EQ(wa::plan_jobs(4, 2, 1).threads, 2);
  EXPECT_EQ(wa::plan_jobs(4, 2, 8).jobs, 4);  // never more jobs than runs
  EXPECT_EQ(wa::plan_jobs(4, 2, 2, 3).threads, 3);
}

TEST(Sweep, TableIsReadBackByReadImpactCsv) {
  std::vector<wa::SweepRow> rows(4);
  rows[0] = {2, 300, 213.25, "perforated", 12.5, "d/v_300", 0, ""};
  rows[1] = {2, 150, 0, "stopped", 20.0, "d/v_150", 0, ""};
  rows[2] = {2, 200, 35.5, "in_contact_at_end", 30.0, "d/v_200", 0, ""};
  rows[3] = {2, 250, std::numeric_limits<double>::quiet_NaN(), "failed", 1.0, "d/v_250", 1,
             "total energy grew\nby 6 %"};
  const fs::path dir = temp_dir("sweep_csv");
  const std::string path = (dir / "sweep.csv").string();
  wa::write_sweep_csv(path, rows);

  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "layers,vi_m_s,vr_m_s,outcome,wall_seconds");

  const auto pts = wa::read_impact_csv(path);
  ASSERT_EQ(pts.size(), 3u);  // the failed run is a comment line
  EXPECT_EQ(pts[0].layers, 2);
  EXPECT_DOUBLE_EQ(pts[0].vi_m_s, 300);
  EXPECT_DOUBLE_EQ(pts[0].vr_m_s, 213.25);
  EXPECT_DOUBLE_EQ(pts[1].vr_m_s, 0);
  EXPECT_DOUBLE_EQ(pts[2].vi_m_s, 200);
  // ... and the failure is recorded in the file, on one line.
  const std::string text = wa::sweep_csv(rows);
  EXPECT_NE(text.find("# failed: 2,250,,failed,1.000: total energy grew by 6 %\n"), std::string::npos) << text;
  // `weft fit`'s reader fits it, leaving out the run still in contact (its Vr is no residual velocity).
  EXPECT_EQ(pts[2].outcome, "in_contact_at_end");
  const auto fits = wa::fit_all(pts, "least_squares", 0.0);
  ASSERT_EQ(fits.size(), 1u);
  EXPECT_EQ(fits[0].points_used, 2);
  EXPECT_EQ(fits[0].points_skipped, 1);
  fs::remove_all(dir);
}

TEST(Sweep, JobRunnerRecordsFailuresWithoutStopping) {
  const fs::path dir = temp_dir("jobs");
  std::vector<wa::RunJob> jobs(3);
  jobs[0].args = {"-c", "echo fine; mkdir -p \"$0\"; echo '{\"outcome\":\"stopped\",\"residual_velocity_m_s\":0}' > \"$0/summary.json\"", (dir / "a").string()};
  jobs[0].out_dir = (dir / "a").string();
  jobs[1].args = {"-c", "echo 'weft: run failed: it went unstable' >&2; exit 1"};
  jobs[1].out_dir = (dir / "b").string();
  jobs[2].args = {"-c", "kill -9 $$"};
  jobs[2].out_dir = (dir / "c").string();
  int started = 0, finished = 0;
  wa::run_jobs("/bin/sh", jobs, wa::JobPlan{2, 1}, [&](const wa::RunJob&) { ++started; }, [&](const wa::RunJob&) { ++finished; });
  EXPECT_EQ(started, 3);
  EXPECT_EQ(finished, 3);
  EXPECT_EQ(jobs[0].exit_code, 0);
  EXPECT_EQ(jobs[0].summary["outcome"], "stopped");
  EXPECT_EQ(jobs[1].exit_code, 1);
  EXPECT_EQ(jobs[1].message, "weft: run failed: it went unstable");
  EXPECT_EQ(jobs[2].exit_code, 128 + 9);
  const auto r0 = wa::sweep_row(jobs[0], 100, 1), r1 = wa::sweep_row(jobs[1], 200, 1);
  EXPECT_EQ(r0.outcome, "stopped");
  EXPECT_FALSE(r0.failed());
  EXPECT_TRUE(r1.failed());
  EXPECT_TRUE(std::isnan(r1.vr_m_s));
  fs::remove_all(dir);
}

#ifdef WEFT_EXE
// The real thing: `weft run` children on a 1 cm x 1 cm patch (as tests/test_impact.cpp), two
// speeds, a short end time.
TEST(Sweep, SweepsATinyScenario) {
  const fs::path dir = temp_dir("sweep_run");
  const fs::path scenario = dir / "patch.toml";
  std::ofstream(scenario) << weft::test::test_patch_toml("test_patch") << R"([run]
end_time_us = 4
[output]
history_interval_us = 1.0
)";
  wa::SweepOptions o;
  o.scenario_path = scenario.string();
  o.velocities_m_s = {600, 50};
  o.overrides = {"fabric.layers=1"};
  o.out_dir = (dir / "sweep").string();
  o.plan = wa::plan_jobs(2, 2);
  o.quiet = true;
  const auto t0 = std::chrono::steady_clock::now();
  const auto rows = wa::run_sweep(WEFT_EXE, o);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& r : rows) {
    EXPECT_FALSE(r.failed()) << r.message;
    EXPECT_EQ(r.layers, 1);
    EXPECT_TRUE(fs::exists(fs::path(r.run_dir) / "summary.json"));
    EXPECT_TRUE(fs::exists(fs::path(r.run_dir) / "run.log"));
  }
  EXPECT_DOUBLE_EQ(rows[0].vi_m_s, 600);
  EXPECT_EQ(fs::path(rows[1].run_dir).filename(), "v_50");
  // 4 us is too short to decide, so both are still in contact, and slower than they started.
  EXPECT_GT(rows[0].vr_m_s, 0);
  EXPECT_LT(rows[0].vr_m_s, 600);
  const auto pts = wa::read_impact_csv(o.out_dir + "/sweep.csv");
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_DOUBLE_EQ(pts[1].vi_m_s, 50);
  EXPECT_LT(wall, 60);
  // Bad input is refused before anything runs.
  o.overrides = {"fabric.layerz=1"};
  o.out_dir = (dir / "bad").string();
  EXPECT_THROW(wa::run_sweep(WEFT_EXE, o), weft::InputError);
  EXPECT_FALSE(fs::exists(dir / "bad"));
  fs::remove_all(dir);
}
#endif
