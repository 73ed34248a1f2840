// weft render and weft plot (src/io/render.cpp, src/io/plot.cpp): the PNGs decode (cairo's own PNG
// reader) with the requested size and are not blank; bad arguments are InputErrors.
#include <gtest/gtest.h>

#include <cairo.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <unistd.h>

#include "driver/run.hpp"
#include "io/render.hpp"
#include "io/scenario.hpp"
#include "support/test_patch.hpp"

using namespace weft;
namespace fs = std::filesystem;

namespace {

struct Png {
  int width = 0, height = 0;
  std::size_t colours = 0;  // distinct pixel values
};

Png decode(const std::string& path) {
  Png out;
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    out.width = cairo_image_surface_get_width(s);
    out.height = cairo_image_surface_get_height(s);
    cairo_surface_flush(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    const int stride = cairo_image_surface_get_stride(s);
    std::set<std::uint32_t> seen;
    for (int y = 0; y < out.height; ++y)
      for (int x = 0; x < out.width; ++x)
        seen.insert(reinterpret_cast<const std::uint32_t*>(data + y * stride)[x] & 0xffffffu);
    out.colours = seen.size();
  }
  cairo_surface_destroy(s);
  return out;
}

// One small run with snapshots (1 us), shared by the tests of this file (ctest runs each test in
// its own process, so it runs once per test).
class Render : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = (fs::temp_directory_path() / ("weft_render_" + std::to_string(getpid()))).string();
    fs::remove_all(dir_);
    const Scenario s = scenario_from_string(test::test_patch_toml("render_patch") + R"(velocity_m_s = 600
[run]
end_time_us = 1.0
[output]
snapshot_interval_us = 0.5
)", "render_patch.toml");
    RunOptions opt;
    opt.out_dir = dir_;
    opt.quiet = true;
    run_scenario(s, opt);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string dir_;
};
std::string Render::dir_;

}  // namespace

TEST_F(Render, BothViewsDecodeWithTheRequestedSize) {
  RenderOptions o;
  o.time_us = 0.6;
  o.width = 640;
  o.height = 300;
  o.out = dir_ + "/both.png";
  const RenderResult r = render_run(dir_, o);
  EXPECT_EQ(r.path, o.out);
  EXPECT_NEAR(r.time_us, 0.5, 0.03);  // the nearest snapshot (0, 0.5, 1.0 us)
  const Png png = decode(o.out);
  EXPECT_EQ(png.width, 640);
  EXPECT_EQ(png.height, 300);
  EXPECT_GT(png.colours, 50u);  // fabric colours, grey projectile, text, colour bar
}

TEST_F(Render, EveryFieldAndViewDraws) {
  for (const auto& field : render_fields())
    for (const std::string view : {"oblique", "side"}) {
      RenderOptions o;
      o.time_us = 0;
      o.field = field;
      o.view = view;
      o.width = 320;
      o.height = 240;
      const RenderResult r = render_run(dir_, o);  // default name in the run folder
      EXPECT_EQ(r.time_us, 0.0);
      EXPECT_EQ(fs::path(r.path).parent_path(), fs::path(dir_));
      const Png png = decode(r.path);
      EXPECT_EQ(png.width, 320) << field << " " << view;
      EXPECT_EQ(png.height, 240);
      EXPECT_GT(png.colours, 8u) << field << " " << view;
    }
}

TEST_F(Render, BadArgumentsAreInputErrors) {
  RenderOptions o;
  EXPECT_THROW(render_run(dir_ + "/does_not_exist", o), InputError);
  fs::create_directories(dir_ + "/empty");
  EXPECT_THROW(render_run(dir_ + "/empty", o), InputError);  // no snapshots
  o.field = "colour";
  EXPECT_THROW(render_run(dir_, o), InputError);
  o.field = "damage";
  o.view = "top";
  EXPECT_THROW(render_run(dir_, o), InputError);
  o.view = "both";
  o.width = 10;
  EXPECT_THROW(render_run(dir_, o), InputError);
}

TEST_F(Render, HistoryPlotsDecode) {
  const auto paths = plot_history(dir_, dir_ + "/plots", 500, 320);
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(fs::path(paths[0]).filename(), "velocity.png");
  EXPECT_EQ(fs::path(paths[1]).filename(), "energy.png");
  for (const auto& p : paths) {
    const Png png = decode(p);
    EXPECT_EQ(png.width, 500) << p;
    EXPECT_EQ(png.height, 320) << p;
    EXPECT_GT(png.colours, 8u) << p;
  }
  EXPECT_THROW(plot_history(dir_ + "/empty"), InputError);  // no history.csv
}
