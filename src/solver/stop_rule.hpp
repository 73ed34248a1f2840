#pragma once
// When an impact is decided (model.md "Residual velocity").
//  - stopped: the projectile's axial velocity has reached zero;
//  - perforated: its nose has passed the stack, no intact fabric that is still joined to the target
//    lies ahead of its leading surface inside its silhouette, and its axial velocity has settled
//    (changed by less than settle_fraction over settle_us). Debris and detached fragments may ride
//    on the nose: they are what "settled" waits for.
// A perforation is judged by geometry and connectivity, not by which projectile particles touch
// fabric: a projectile resting in a dimple of intact fabric, whatever its shape and attitude
// (chisel FSP, flat cylinder, edge-on disk, yawed or oblique), is never perforated.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace weft {

class Simulation;

// What the projectile has in front of it (FabricAheadProbe::probe).
struct FabricAhead {
  int intact = 0;    // intact fabric particles (damage < 1) ahead of the leading surface, in the silhouette
  int attached = 0;  // of those, joined to a fixed particle through bars that carry load
  int failed = 0;    // failed fabric particles (damage 1) ahead: debris
  int silhouette_cells = 0;  // cells of the projectile's silhouette grid (it was found)
};

// Looks along the projectile's flight for fabric in front of it. The silhouette is the union of
// the projectile particles' bounding discs projected on the plane normal to the flight; over each
// cell of a grid on that plane the leading surface is the farthest point of those particles along
// the flight. A fabric particle is ahead when its centre projects into the silhouette and its
// near side (centre plus its smallest semi-axis) lies beyond the leading surface there: fabric
// pressed against the nose counts, fabric beside the projectile or behind it does not.
// Needs the particles at the simulation's time (no drift pending).
class FabricAheadProbe {
 public:
  FabricAhead probe(const Simulation& sim);
  // Per fabric particle, whether a path of bars that carry load (damage_of < 1, eq 4.31) joins it
  // to a fixed particle or to a friction clamp's gripped one. Damage only grows, so the set depends only on the count of failed
  // particles and is rebuilt when that changes.
  const std::vector<std::uint8_t>& attached(const Simulation& sim);

 private:
  std::vector<double> front_;
  std::vector<std::uint8_t> attached_;
  std::vector<std::int32_t> queue_;
  long attached_failed_ = -1;  // failed particles attached_ was built for (-1: not built)
};

// The stop rule's own state, saved in checkpoints (trivially copyable).
struct StopRuleState {
  double clear_since = -1;  // since when the nose is past and nothing attached is ahead (-1: not clear)
  double v_clear = 0;       // axial velocity at clear_since, cm/us
  double next_probe = 0;    // time of the next look at the fabric ahead, us
  double probe_time = -1;   // time of the last look (-1: none yet)
  double nose_depth = 0;    // at the last look, cm
  double velocity_change = 0;  // |v - v_clear| / |v| at the last look once the window was full
  FabricAhead ahead;           // what the last look found
  bool past = false;           // the nose had passed the stack after the last step
};

class StopRule {
 public:
  static constexpr double settle_us = 5.0;          // the window over which the velocity must settle
  static constexpr double settle_fraction = 1e-3;   // the change it may have over that window
  static constexpr double probe_interval_us = 0.2;  // between looks at the fabric ahead

  // pass_depth: how far the nose must travel to have passed the stack (its thickness plus the
  // projectile's standoff), cm.
  explicit StopRule(double pass_depth) : pass_depth_(pass_depth) {}
  StopRuleState state;

  // Whether the step ending at t_next must end observed so the rule can look at the fabric.
  bool wants_look(double t_next) const { return state.past && t_next >= state.next_probe - 1e-12; }
  // After each step: the nose's depth and velocity, and (when the step ended observed) a look
  // at the fabric if one is due. Returns true when the run is perforated.
  bool after_step(Simulation& sim, bool observed);
  // At the end time, undecided: perforated if past, nothing attached ahead, and the axial force
  // would change the velocity by less than settle_fraction over settle_us.
  bool perforated_at_end(Simulation& sim);
  // The clause that decided, with the quantities it tested (summary.json "outcome_decision").
  nlohmann::json evidence(const Simulation& sim, const std::string& clause) const;
  std::string perforation_reason() const;

 private:
  void look(Simulation& sim);
  double pass_depth_;
  FabricAheadProbe probe_;
};

}  // namespace weft
