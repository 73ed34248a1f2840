#!/usr/bin/env python3
"""Where one step's time goes: LAMMPS's timing sections beside weft's phases, both in ns per
particle-step, grouped by what the two codes do alike (bench/compare_lammps.sh prints it after
each ratio).

  python3 bench/time_breakdown.py LAMMPS_LOG WEFT_JSON

LAMMPS_LOG is the log of one LAMMPS run: its last "Loop time of T on P procs for S steps with N
atoms" line and the "MPI task timing breakdown" table after it (each section's average time over
the ranks). WEFT_JSON is the report of `weft bench --json` (its phase_ns_per_particle_step and
ns_per_particle_step). Exit code 1, with a message, where either lacks what is needed.

The groups: neighbour lists (LAMMPS's Neigh; weft's build and check), bonds (Bond; weft's bars
and their damage), pair interactions (Pair; weft's overlaps and pressures, contact forces, friction
heat and the heat deposit), integration (Modify: LAMMPS's fixes nve/sphere, rigid and setforce;
weft's kicks, drift and rigid-body sums), and the rest (LAMMPS's Comm, Output, Other and any other
section; weft's step time not in a named phase).
"""
import json
import re
import sys

GROUPS = [
    ("neighbour lists", ["Neigh"], ["neighbor_build", "neighbor_check"]),
    ("bonds and bars", ["Bond"], ["bars", "damage"]),
    ("pair interactions", ["Pair"], ["overlaps_pressures", "contacts", "friction_heat", "heat"]),
    ("integration", ["Modify"], ["kick_drift_shape", "kick_time_step", "bodies"]),
]
LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.M)


def lammps_sections(text):
    """The loop time in s, steps, atoms, and {section: average seconds} of the log's last run."""
    loops = list(LOOP.finditer(text))
    if not loops:
        raise ValueError("no 'Loop time of' line")
    last = loops[-1]
    loop_s, steps, atoms = float(last.group(1)), int(last.group(3)), int(last.group(4))
    sections = {}
    for line in text[last.end():].splitlines():
        if sections and not line.strip():
            break  # (the table ends at its first blank line)
        m = re.match(r"^(\w+)\s*\|(.*)$", line)
        if not m or m.group(1) == "Section":
            continue
        fields = m.group(2).split("|")
        sections[m.group(1)] = float(fields[1])  # min | avg | max | %varavg | %total
    if not sections:
        raise ValueError("no timing breakdown after the last 'Loop time of' line")
    return loop_s, steps, atoms, sections


def breakdown(log_text, report):
    """Rows (name, LAMMPS ns, weft ns), the last one the whole step."""
    loop_s, steps, atoms, sections = lammps_sections(log_text)
    to_ns = 1e9 / (steps * atoms)
    phases = report["phase_ns_per_particle_step"]
    rows, named_l, named_w = [], set(), 0.0
    for name, lsec, wphases in GROUPS:
        missing = [k for k in wphases if k not in phases]
        if missing:
            raise ValueError(f"weft's report has no phase {', '.join(missing)}")
        lns = sum(sections.get(k, 0.0) for k in lsec) * to_ns
        wns = sum(phases[k] for k in wphases)
        named_l.update(lsec)
        named_w += wns
        rows.append((name, lns, wns))
    rest_l = sum(v for k, v in sections.items() if k not in named_l) * to_ns
    rows.append(("the rest", rest_l, report["ns_per_particle_step"] - named_w))
    rows.append(("the whole step", loop_s * to_ns, report["ns_per_particle_step"]))
    return rows


def main(argv):
    if len(argv) != 3:
        print("usage: time_breakdown.py LAMMPS_LOG WEFT_JSON", file=sys.stderr)
        return 2
    try:
        with open(argv[1]) as f:
            log_text = f.read()
        with open(argv[2]) as f:
            report = json.load(f)
        rows = breakdown(log_text, report)
    except (OSError, ValueError, KeyError) as e:
        print(f"time breakdown: {e}", file=sys.stderr)
        return 1
    print("where the time goes, ns per particle-step:   LAMMPS     weft")
    for name, lns, wns in rows:
        print(f"  {name + ':':<40} {lns:8.1f} {wns:8.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
