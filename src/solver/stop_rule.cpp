#include "solver/stop_rule.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/units.hpp"
#include "solver/simulation.hpp"

namespace weft {

namespace {
constexpr double none = -std::numeric_limits<double>::infinity();

// A grid on the plane normal to the flight: cell (a, b) covers [u0 + a c, u0 + (a+1) c) x [v0 + b c, ...).
struct SilhouetteGrid {
  Vec3 e1, e2, d;  // the plane's axes and the flight direction
  double u0 = 0, v0 = 0, cell = 1;
  long nu = 0, nv = 0;
  long index(double u, double v) const {
    const long a = static_cast<long>(std::floor((u - u0) / cell));
    const long b = static_cast<long>(std::floor((v - v0) / cell));
    return (a < 0 || b < 0 || a >= nu || b >= nv) ? -1 : a + nu * b;
  }
};

double largest_semi_axis(const ParticleState& p, std::size_t i) { return std::max({p.ax[i], p.ay[i], p.az[i]}); }
double smallest_semi_axis(const ParticleState& p, std::size_t i) { return std::min({p.ax[i], p.ay[i], p.az[i]}); }

// The flight direction: the projectile's velocity, or its initial direction once it has all but stopped.
Vec3 flight_direction(const Simulation& sim) {
  const Vec3 v = sim.bodies[0].velocity;
  const double speed = norm(v);
  return speed > 1e-6 ? v / speed : sim.initial_direction();
}

// The grid over the projectile's silhouette, cells half its smallest particle's bounding radius
// (coarser where that would pass four million cells).
SilhouetteGrid silhouette_grid(const Simulation& sim) {
  const auto& p = sim.particles;
  const auto& b = sim.bodies[0];
  SilhouetteGrid g;
  g.d = flight_direction(sim);
  const Vec3 helper = std::abs(g.d.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  g.e1 = cross(g.d, helper);
  g.e1 = g.e1 / norm(g.e1);
  g.e2 = cross(g.d, g.e1);
  double ulo = 1e300, uhi = -1e300, vlo = 1e300, vhi = -1e300, rmin = 1e300;
  for (std::size_t j = b.first; j < b.first + b.count; ++j) {
    const Vec3 x = p.position(j);
    const double r = largest_semi_axis(p, j);
    ulo = std::min(ulo, dot(x, g.e1) - r); uhi = std::max(uhi, dot(x, g.e1) + r);
    vlo = std::min(vlo, dot(x, g.e2) - r); vhi = std::max(vhi, dot(x, g.e2) + r);
    rmin = std::min(rmin, r);
  }
  g.cell = 0.5 * rmin;
  const double area = (uhi - ulo) * (vhi - vlo);
  if (area / (g.cell * g.cell) > 4e6) g.cell = std::sqrt(area / 4e6);
  g.u0 = ulo;
  g.v0 = vlo;
  g.nu = static_cast<long>(std::ceil((uhi - ulo) / g.cell)) + 1;
  g.nv = static_cast<long>(std::ceil((vhi - vlo) / g.cell)) + 1;
  return g;
}

// front[cell]: the farthest point along the flight of the projectile particles whose bounding
// disc covers the cell's centre (a sphere's front over that centre), or -inf outside the silhouette.
int leading_surface(const Simulation& sim, const SilhouetteGrid& g, std::vector<double>& front) {
  const auto& p = sim.particles;
  const auto& b = sim.bodies[0];
  front.assign(static_cast<std::size_t>(g.nu * g.nv), none);
  for (std::size_t j = b.first; j < b.first + b.count; ++j) {
    const Vec3 x = p.position(j);
    const double r = largest_semi_axis(p, j), u = dot(x, g.e1), v = dot(x, g.e2), s = dot(x, g.d);
    const long a0 = std::max(0L, static_cast<long>(std::floor((u - r - g.u0) / g.cell)));
    const long a1 = std::min(g.nu - 1, static_cast<long>(std::floor((u + r - g.u0) / g.cell)));
    const long b0 = std::max(0L, static_cast<long>(std::floor((v - r - g.v0) / g.cell)));
    const long b1 = std::min(g.nv - 1, static_cast<long>(std::floor((v + r - g.v0) / g.cell)));
    for (long cb = b0; cb <= b1; ++cb)
      for (long ca = a0; ca <= a1; ++ca) {
        const double du = g.u0 + (ca + 0.5) * g.cell - u, dv = g.v0 + (cb + 0.5) * g.cell - v;
        const double rho2 = du * du + dv * dv;
        if (rho2 > r * r) continue;
        double& f = front[static_cast<std::size_t>(ca + g.nu * cb)];
        f = std::max(f, s + std::sqrt(r * r - rho2));
      }
  }
  return static_cast<int>(std::count_if(front.begin(), front.end(), [](double f) { return f > none; }));
}
}  // namespace

const std::vector<std::uint8_t>& FabricAheadProbe::attached(const Simulation& sim) {
  const auto& p = sim.particles;
  const auto& bonds = sim.bonds;
  const long failed = sim.failed_particles();
  if (failed == attached_failed_ && attached_.size() == p.size()) return attached_;
  attached_.assign(p.size(), 0);
  queue_.clear();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.fixed[i] && p.kind[i] == static_cast<std::uint8_t>(ParticleKind::fabric)) {
      attached_[i] = 1;
      queue_.push_back(static_cast<std::int32_t>(i));
    }
  for (const std::int32_t i : sim.gripped()) {  // a friction clamp holds its band as a fixed one does
    attached_[static_cast<std::size_t>(i)] = 1;
    queue_.push_back(i);
  }
  for (std::size_t head = 0; head < queue_.size(); ++head) {
    const std::int32_t i = queue_[head];
    if (static_cast<std::size_t>(i) >= bonds.bonded_end) continue;
    for (std::int32_t k = bonds.offset[i]; k < bonds.offset[i + 1]; ++k) {
      const std::int32_t j = bonds.half_partner[k];
      if (attached_[j] || BondTable::damage_of(p.damage, i, j) >= 1.0) continue;
      attached_[j] = 1;
      queue_.push_back(j);
    }
  }
  attached_failed_ = failed;
  return attached_;
}

FabricAhead FabricAheadProbe::probe(const Simulation& sim) {
  FabricAhead out;
  if (sim.bodies.empty() || sim.bodies[0].count == 0) return out;
  const auto& p = sim.particles;
  const SilhouetteGrid g = silhouette_grid(sim);
  out.silhouette_cells = leading_surface(sim, g, front_);
  const std::vector<std::uint8_t>* joined = nullptr;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.kind[i] != static_cast<std::uint8_t>(ParticleKind::fabric)) continue;
    const Vec3 x = p.position(i);
    const long c = g.index(dot(x, g.e1), dot(x, g.e2));
    const double front = c < 0 ? none : front_[static_cast<std::size_t>(c)];  // (none: outside the silhouette)
    if (front == none || !(dot(x, g.d) + smallest_semi_axis(p, i) > front)) continue;
    if (p.damage[i] >= 1.0) {
      ++out.failed;
      continue;
    }
    ++out.intact;
    if (!joined) joined = &attached(sim);  // (only built when something intact is ahead)
    out.attached += (*joined)[i];
  }
  return out;
}

bool StopRule::after_step(Simulation& sim, bool observed) {
  auto& st = state;
  const double t = sim.time();
  const bool was_past = st.past;
  st.past = sim.projectile_nose_depth() > pass_depth_;
  if (!st.past) {
    st.clear_since = -1;
    return false;
  }
  // A look is due on the steps wants_look() named before they ran (past before the step too), so
  // a run that continues its steps looks at the same times as one that observes every step.
  if (!was_past || !observed || t < st.next_probe - 1e-12) return false;
  look(sim);
  if (st.ahead.attached > 0) {
    st.clear_since = -1;
    return false;
  }
  const double v = sim.projectile_axial_velocity();
  if (st.clear_since < 0 || t - st.clear_since < settle_us - 1e-9) {
    if (st.clear_since < 0) {
      st.clear_since = t;
      st.v_clear = v;
    }
    return false;
  }
  st.velocity_change = std::abs(v - st.v_clear) / std::max(std::abs(v), 1e-300);
  if (st.velocity_change < settle_fraction) return true;
  st.clear_since = t;  // still slowing (a fragment or debris on the nose): a new window
  st.v_clear = v;
  return false;
}

void StopRule::look(Simulation& sim) {
  state.ahead = probe_.probe(sim);
  state.probe_time = sim.time();
  state.nose_depth = sim.projectile_nose_depth();
  state.next_probe = sim.time() + probe_interval_us;
}

bool StopRule::perforated_at_end(Simulation& sim) {
  if (sim.bodies.empty() || sim.drift_pending()) return false;
  if (!(sim.projectile_nose_depth() > pass_depth_)) return false;
  look(sim);
  if (state.ahead.attached > 0) return false;
  const auto& b = sim.bodies[0];
  const double a = dot(b.force, sim.initial_direction()) / b.mass;
  const double v = sim.projectile_axial_velocity();
  state.velocity_change = std::abs(a) * settle_us / std::max(std::abs(v), 1e-300);
  return state.velocity_change < settle_fraction;
}

std::string StopRule::perforation_reason() const {
  return fmt::format("nose {:.3f} cm past its start (the stack is passed at {:.3f} cm), no intact fabric joined to "
                     "the target ahead of it ({} intact fragment particles, {} failed), velocity changed by {:.3f} % "
                     "over {:.1f} us (< {:.1f} %), t = {:.3f} us",
                     state.nose_depth, pass_depth_, state.ahead.intact - state.ahead.attached, state.ahead.failed,
                     100 * state.velocity_change, settle_us, 100 * settle_fraction, state.probe_time);
}

nlohmann::json StopRule::evidence(const Simulation& sim, const std::string& clause) const {
  nlohmann::json e;
  e["clause"] = clause;
  e["time_us"] = sim.time();
  e["axial_velocity_m_s"] = sim.projectile_axial_velocity() * units::cm_us_to_m_s;
  e["nose_depth_cm"] = sim.projectile_nose_depth();
  e["pass_depth_cm"] = pass_depth_;
  if (state.probe_time >= 0) {
    e["last_look_us"] = state.probe_time;
    e["silhouette_cells"] = state.ahead.silhouette_cells;
    e["intact_ahead"] = state.ahead.intact;
    e["attached_ahead"] = state.ahead.attached;
    e["detached_ahead"] = state.ahead.intact - state.ahead.attached;
    e["failed_ahead"] = state.ahead.failed;
  }
  e["clear_since_us"] = state.clear_since >= 0 ? nlohmann::json(state.clear_since) : nlohmann::json(nullptr);
  e["velocity_change_fraction"] = state.velocity_change;
  e["settle_fraction"] = settle_fraction;
  e["settle_us"] = settle_us;
  return e;
}

}  // namespace weft
