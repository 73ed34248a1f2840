// `weft validate`: cases from the reference data, "not available" cases, the error table, the
// report, and the plots (PNG files from validation/plot_validation.py on tiny fake data).
#include "analysis/validation.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "io/scenario.hpp"

namespace wa = weft::analysis;
namespace fs = std::filesystem;

namespace {
fs::path temp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("weft_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

bool have_reference_data() { return fs::exists(fs::path(wa::default_reference_data_dir()) / "fsp_paper_simulation.csv"); }

// A small reference data set in a temporary folder (so the tests do not need ../shared).
fs::path fake_data(const fs::path& dir) {
  std::ofstream(dir / "fsp_two_fixed_two_free.csv") << "# fake\ntest,layers,vi_m_s,vr_m_s\n1,1,200,120\n2,1,300,250\n";
  std::ofstream(dir / "fsp_two_fixed_two_free_fit.csv") << "layers,v0_m_s,alpha_m_s,beta,v50_m_s\n1,36,99.8,1.77,120\n";
  std::ofstream(dir / "fsp_paper_simulation.csv")
      << "layers,vi_m_s,vr_correlation_m_s,vr_paper_sim_m_s\n1,200,130,102\n1,300,255,258\n1,400,362,351\n";
  std::ofstream(dir / "al_cylinder_two_clamped_two_free.csv")
      << "test,type,layers,vi_m_s,vr_exp_m_s,vr_paper_sim_m_s\n9,neat,1,306,288,282\n10,neat,2,303,253,255\n"
         "5,stf,1,298,285,269\n";
  return dir;
}

wa::ValidationCase* find(std::vector<wa::ValidationCase>& cases, const std::string& id) {
  for (auto& c : cases)
    if (c.id == id) return &c;
  return nullptr;
}
}  // namespace

TEST(Validation, CasesOfTheReferenceTables) {
  if (!have_reference_data()) GTEST_SKIP() << "no reference data at " << wa::default_reference_data_dir();
  const auto data = wa::load_reference_data(wa::default_reference_data_dir());
  EXPECT_EQ(data.fsp_paper.size(), 19u);
  EXPECT_EQ(data.al_cylinder.size(), 8u);
  EXPECT_EQ(data.fsp_experiments.size(), 22u);
  const auto full = wa::validation_cases(data, "all", wa::validation_resolution("full"), {});
  EXPECT_EQ(full.size(), 19u + 8u);
  const auto coarse = wa::validation_cases(data, "all", wa::validation_resolution("coarse"), {});
  EXPECT_EQ(coarse.size(), 9u + 8u);
  for (const auto& c : full) {
    if (c.suite != "fsp") continue;
    // eq 2.1 with the fitted parameters reproduces Table 4.4's correlation column
    EXPECT_NEAR(c.vr_correlation_m_s, c.vr_correlation_table_m_s, 1.0) << c.id;
    EXPECT_EQ(c.end_time_us, 150);
  }
  // Every case's scenario is a valid weft scenario (STF ones once the treatment exists).
  for (const auto& c : full) {
    try {
      const auto s = weft::scenario_from_string(c.scenario_toml, c.id + ".toml");
      EXPECT_EQ(s.fabric.layers, c.layers);
      EXPECT_DOUBLE_EQ(s.projectile.velocity_m_s, c.vi_m_s);
      EXPECT_EQ(s.target.fixture, c.suite == "fsp" ? "strip_two_fixed_two_free" : "strip_two_clamped_two_free");
      EXPECT_DOUBLE_EQ(s.target.span_cm, c.suite == "fsp" ? 10.16 : 20.32);
    } catch (const weft::InputError& e) {
      EXPECT_EQ(c.treatment, "stf") << e.what();
    }
  }
  wa::CaseFilter f;
  f.layers = {1};
  f.max_cases = 2;
  const auto two = wa::validation_cases(data, "fsp", wa::validation_resolution("coarse"), f);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].id, "fsp_L1_v300");
  EXPECT_EQ(two[1].id, "fsp_L1_v200");
  f = {};
  f.treatment = "stf";
  f.layers = {2, 3};
  const auto stf = wa::validation_cases(data, "all", wa::validation_resolution("coarse"), f);
  ASSERT_EQ(stf.size(), 2u);
  EXPECT_EQ(stf[0].id, "al_stf_L2_v301");
  EXPECT_DOUBLE_EQ(stf[1].vr_exp_m_s, 0);
  EXPECT_THROW(wa::validation_resolution("medium"), wa::InputError);
  EXPECT_THROW(wa::validation_cases(data, "steel_disk", wa::validation_resolution("coarse"), {}), wa::InputError);
}

TEST(Validation, OverridesReachEveryCaseAndTheReport) {
  const fs::path dir = temp_dir("validate_set");
  const auto data = wa::load_reference_data(fake_data(dir).string());
  wa::CaseFilter f;
  f.overrides = {"physics.friction_coefficient=0", "run.time_step_safety=0.4"};
  const auto cases = wa::validation_cases(data, "all", wa::validation_resolution("coarse"), f);
  const auto plain = wa::validation_cases(data, "all", wa::validation_resolution("coarse"), {});
  ASSERT_EQ(cases.size(), plain.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto s = weft::scenario_from_string(cases[i].scenario_toml, cases[i].id + ".toml");
    EXPECT_DOUBLE_EQ(s.physics.friction_coefficient, 0.0) << cases[i].id;
    EXPECT_DOUBLE_EQ(s.run.time_step_safety, 0.4) << cases[i].id;
    // everything else is the case's own scenario
    const auto p = weft::scenario_from_string(plain[i].scenario_toml, plain[i].id + ".toml");
    EXPECT_DOUBLE_EQ(s.projectile.velocity_m_s, p.projectile.velocity_m_s);
    EXPECT_EQ(s.fabric.layers, p.fabric.layers);
    EXPECT_EQ(s.fabric.treatment, p.fabric.treatment);
    EXPECT_NE(cases[i].scenario_toml, plain[i].scenario_toml);  // so --reuse tells them apart
  }
  f.overrides = {"physics.no_such_key=1"};
  EXPECT_THROW(wa::validation_cases(data, "fsp", wa::validation_resolution("coarse"), f), wa::InputError);
  wa::ReportInfo info;
  info.overrides = {"physics.friction_coefficient=0"};
  const std::string md = wa::report_markdown(data, cases, wa::suite_errors(data, cases), {}, info);
  EXPECT_NE(md.find("Not the default physics"), std::string::npos);
  EXPECT_NE(md.find("physics.friction_coefficient=0"), std::string::npos);
  EXPECT_NE(md.find("reference resolution of section 4.2"), std::string::npos);
  // a coarser yarn scale is a resolution, stated as one (and not claimed to be the reference's)
  info.overrides = {"fabric.yarn_scale=3"};
  const std::string coarse = wa::report_markdown(data, cases, wa::suite_errors(data, cases), {}, info);
  EXPECT_NE(coarse.find("Coarse yarns"), std::string::npos);
  EXPECT_NE(coarse.find("fabric.yarn_scale=3"), std::string::npos);
  EXPECT_EQ(coarse.find("reference resolution of section 4.2"), std::string::npos);
  EXPECT_EQ(coarse.find("Not the default physics"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Validation, EveryRunWritesCheckpoints) {
  const fs::path dir = temp_dir("validate_ckp");
  const auto data = wa::load_reference_data(fake_data(dir).string());
  wa::CaseFilter f;
  f.max_cases = 1;
  auto cases = wa::validation_cases(data, "fsp", wa::validation_resolution("coarse"), f);
  ASSERT_EQ(cases.size(), 1u);
  // A stand-in for weft that records its arguments in the run folder (argument 4) and fails.
  const fs::path exe = dir / "fake_weft.sh";
  std::ofstream(exe) << "#!/bin/sh\necho \"$@\" > \"$4/args.txt\"\nexit 1\n";
  fs::permissions(exe, fs::perms::owner_all);
  wa::run_validation_cases(exe.string(), cases, (dir / "out").string(), wa::plan_jobs(1, 1), false, true);
  std::ifstream in(dir / "out" / "fsp" / cases[0].id / "args.txt");
  std::string args((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(args.find("--set output.checkpoint_interval_us=10"), std::string::npos) << args;
  EXPECT_EQ(cases[0].status, "failed");
  fs::remove_all(dir);
}

TEST(Validation, UnavailableCasesAreRecordedNotFatal) {
  const fs::path dir = temp_dir("validate_na");
  const auto data = wa::load_reference_data(fake_data(dir).string());
  auto cases = wa::validation_cases(data, "al_cylinder", wa::validation_resolution("coarse"), {});
  ASSERT_EQ(cases.size(), 3u);
  // /bin/false stands in for weft: the neat cases "fail", the STF case is not run while the
  // scenario parser rejects the STF treatment.
  bool stf_parses = true;
  try {
    weft::scenario_from_string(find(cases, "al_stf_L1_v298")->scenario_toml, "s.toml");
  } catch (const weft::InputError&) {
    stf_parses = false;
  }
  wa::run_validation_cases("/bin/false", cases, (dir / "out").string(), wa::plan_jobs(3, 2), false, true);
  EXPECT_EQ(find(cases, "al_neat_L1_v306")->status, "failed");
  const auto* stf = find(cases, "al_stf_L1_v298");
  if (stf_parses) {
    EXPECT_EQ(stf->status, "failed");
  } else {
    EXPECT_EQ(stf->status, "not_available");
    EXPECT_NE(stf->message.find("stf"), std::string::npos) << stf->message;
    EXPECT_FALSE(fs::exists(dir / "out" / "al_cylinder" / "al_stf_L1_v298" / "run.log"));
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "al_cylinder" / "al_neat_L1_v306" / "scenario.toml"));
  const auto errors = wa::suite_errors(data, cases);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].decided, 0);
  const std::string md = wa::report_markdown(data, cases, errors, {}, {});
  if (!stf_parses) {
    EXPECT_NE(md.find("not available"), std::string::npos);
  }
  EXPECT_NE(md.find("failed"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Validation, ErrorTableAndReport) {
  const fs::path dir = temp_dir("validate_err");
  const auto data = wa::load_reference_data(fake_data(dir).string());
  auto cases = wa::validation_cases(data, "all", wa::validation_resolution("full"), {});
  ASSERT_EQ(cases.size(), 6u);
  // Fake weft results: 300 m/s fsp 10 m/s above the correlation, 400 m/s still in contact
  // (left out of the mean), al neat 1 layer 6 m/s under the experiment.
  auto* a = find(cases, "fsp_L1_v300");
  a->status = "done"; a->outcome = "perforated"; a->vr_weft_m_s = a->vr_correlation_m_s + 10; a->wall_seconds = 600;
  auto* b = find(cases, "fsp_L1_v400");
  b->status = "done"; b->outcome = "in_contact_at_end"; b->vr_weft_m_s = 380;
  auto* c = find(cases, "al_neat_L1_v306");
  c->status = "done"; c->outcome = "perforated"; c->vr_weft_m_s = 282;
  find(cases, "al_stf_L1_v298")->status = "not_available";
  const auto errors = wa::suite_errors(data, cases);
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0].suite, "fsp");
  EXPECT_EQ(errors[0].cases, 3);
  EXPECT_EQ(errors[0].decided, 1);
  EXPECT_NEAR(errors[0].weft_mae_m_s, 10, 1e-9);
  EXPECT_NEAR(errors[0].paper_mae_m_s, std::abs(258 - a->vr_correlation_m_s), 1e-9);
  EXPECT_EQ(errors[0].paper_all, 3);
  EXPECT_EQ(errors[1].versus, "experiment");
  EXPECT_NEAR(errors[1].weft_mae_m_s, 6, 1e-9);
  EXPECT_NEAR(errors[1].paper_mae_m_s, 6, 1e-9);
  EXPECT_NEAR(errors[1].paper_mae_all_m_s, (6 + 2 + 16) / 3.0, 1e-9);

  wa::PlotResult no_plots;
  no_plots.message = "python3-matplotlib is not installed";
  wa::ReportInfo info;
  info.resolution = wa::validation_resolution("full");
  info.command = "weft validate all";
  const std::string md = wa::report_markdown(data, cases, errors, no_plots, info);
  EXPECT_NE(md.find("Resolution **full**"), std::string::npos);
  EXPECT_NE(md.find("| fsp | correlation | 3 | 2 | 1 | 10.0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("<= 380.0"), std::string::npos);
  EXPECT_NE(md.find("10.0 min"), std::string::npos);
  EXPECT_NE(md.find("**No plots:** python3-matplotlib is not installed"), std::string::npos);
  EXPECT_EQ(md.find("reused from earlier runs"), std::string::npos);
  // a reused case states what its run cost when it ran
  a->status = "reused";
  const std::string md2 = wa::report_markdown(data, cases, errors, no_plots, info);
  EXPECT_NE(md2.find("1 case reused from earlier runs (`--reuse`), whose own wall times add up to 10.0 min"),
            std::string::npos) << md2;
  fs::remove_all(dir);
}

TEST(Validation, PlotsArePngFiles) {
  const fs::path dir = temp_dir("validate_png");
  const auto data = wa::load_reference_data(fake_data(dir).string());
  auto cases = wa::validation_cases(data, "all", wa::validation_resolution("full"), {});
  for (auto& c : cases) {
    if (c.treatment == "stf") { c.status = "not_available"; continue; }
    c.status = "done";
    c.outcome = c.vi_m_s > 350 ? "in_contact_at_end" : "perforated";
    c.vr_weft_m_s = 0.9 * c.vi_m_s;
  }
  const auto pd = wa::plot_data(data, cases);
  ASSERT_TRUE(pd["fsp"].contains("1"));
  EXPECT_EQ(pd["fsp"]["1"]["correlation"]["curve"].size(), 201u);
  EXPECT_EQ(pd["al_cylinder"]["stf"]["not_available"].size(), 1u);

  if (wa::find_python_with_matplotlib().empty())
    GTEST_SKIP() << "python3-matplotlib is not importable: plots not tested (apt-get install python3-matplotlib)";
  const auto plots = wa::make_plots(pd, (dir / "out").string());
  ASSERT_TRUE(plots.made) << plots.message;
  ASSERT_EQ(plots.files.size(), 3u);  // fsp_L1, al_cylinder_neat, al_cylinder_stf
  for (const auto& f : plots.files) {
    std::ifstream in(f, std::ios::binary);
    ASSERT_TRUE(in) << f;
    char sig[8] = {};
    in.read(sig, 8);
    EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << f;
    EXPECT_GT(fs::file_size(f), 5000u) << f;
  }
  EXPECT_TRUE(fs::exists(dir / "out" / "fsp_L1.png"));
  fs::remove_all(dir);
}

TEST(Validation, MissingMatplotlibIsStatedClearly) {
  const fs::path dir = temp_dir("validate_nompl");
  const auto data = wa::load_reference_data(fake_data(dir).string());
  const auto cases = wa::validation_cases(data, "fsp", wa::validation_resolution("full"), {});
  ::setenv("WEFT_PYTHON", "/nonexistent/python3", 1);
  const auto plots = wa::make_plots(wa::plot_data(data, cases), (dir / "out").string());
  ::unsetenv("WEFT_PYTHON");
  EXPECT_FALSE(plots.made);
  EXPECT_NE(plots.message.find("python3-matplotlib is not installed"), std::string::npos) << plots.message;
  EXPECT_TRUE(fs::exists(dir / "out" / "plot_data.json"));  // the data are still written
  fs::remove_all(dir);
}
