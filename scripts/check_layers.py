#!/usr/bin/env python3
"""Checks that the folders of src/ (and apps/ above them) form layers.

Every `#include "folder/..."` in a file under src/FOLDER/ or apps/ is an edge from that folder to
the included one. The script prints the folder graph, then fails (exit code 1) when the graph has
a cycle or when a folder includes one that LAYERS puts above it (ARCHITECTURE.md "Layers"). A
cycle is printed with the include lines that make each of its edges, so the line to move is in
front of you.

    scripts/check_layers.py [REPO_ROOT]      (default: the checkout this script is in)
"""
import pathlib
import re
import sys

# Lowest first: a folder may include only itself and folders before it. A new folder under src/
# must be placed here (the check fails on a folder it does not know).
LAYERS = ["core", "state", "materials", "geometry", "interactions", "spec", "solver", "io", "driver",
          "analysis", "apps"]

INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')
SOURCE_SUFFIXES = {".hpp", ".cpp", ".h", ".cc", ".in"}


def folder_of(root, path):
    rel = path.relative_to(root).parts
    if rel[0] == "apps":
        return "apps"
    return rel[1]  # src/FOLDER/...


def read_edges(root):
    """{(from, to): [(file, line number, included path)]} for includes across folders."""
    src = root / "src"
    known = {p.name for p in src.iterdir() if p.is_dir()}
    files = [p for top in ("src", "apps") for p in sorted((root / top).rglob("*"))
             if p.is_file() and p.suffix in SOURCE_SUFFIXES and (top == "apps" or len(p.relative_to(src).parts) > 1)]
    folders = {folder_of(root, p) for p in files}
    edges = {}
    for path in files:
        here = folder_of(root, path)
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m or "/" not in m.group(1):
                continue  # a header of the same folder ("commands.hpp") or not ours
            there = m.group(1).split("/", 1)[0]
            if there not in known or there == here:
                continue
            edges.setdefault((here, there), []).append((path.relative_to(root).as_posix(), number, m.group(1)))
    return folders, edges


def cycles_of(folders, edges):
    """Every elementary cycle, each once, starting at its least folder (the graph is small)."""
    out = {f: sorted(t for (s, t) in edges if s == f) for f in folders}
    found = []

    def walk(start, node, path, on_path):
        for nxt in out.get(node, []):
            if nxt == start:
                found.append(path + [start])
            elif nxt > start and nxt not in on_path:
                on_path.add(nxt)
                walk(start, nxt, path + [nxt], on_path)
                on_path.discard(nxt)

    for f in sorted(folders):
        walk(f, f, [f], {f})
    return found


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)
    folders, edges = read_edges(root.resolve())
    rank = {f: i for i, f in enumerate(LAYERS)}
    order = sorted(folders, key=lambda f: (rank.get(f, len(LAYERS)), f))

    print("folder include graph (each folder -> the folders its files include), lowest layer first:")
    for f in order:
        targets = sorted((t for (s, t) in edges if s == f), key=lambda t: (rank.get(t, len(LAYERS)), t))
        print(f"  {f:<13} -> {', '.join(targets) if targets else '(nothing)'}")

    failed = False
    cycles = cycles_of(folders, edges)
    if cycles:
        failed = True
        print(f"\n{len(cycles)} include cycle(s):")
        for c in cycles:
            print("  " + " -> ".join(c))
            for a, b in zip(c, c[1:]):
                for file, number, inc in edges[(a, b)][:3]:
                    print(f"      {file}:{number}: #include \"{inc}\"")
                if len(edges[(a, b)]) > 3:
                    print(f"      ... and {len(edges[(a, b)]) - 3} more {a} -> {b}")
    else:
        print("\nno include cycle")

    unknown = [f for f in order if f not in rank]
    if unknown:
        failed = True
        print(f"\nfolders missing from the layer order (scripts/check_layers.py LAYERS): {', '.join(unknown)}")
    upward = sorted((k for k in edges if k[0] in rank and k[1] in rank and rank[k[1]] > rank[k[0]]),
                    key=lambda k: (rank[k[0]], rank[k[1]]))
    if upward:
        failed = True
        print("\nincludes of a higher layer (order: " + " < ".join(LAYERS) + "):")
        for a, b in upward:
            for file, number, inc in edges[(a, b)]:
                print(f"  {a} -> {b}: {file}:{number}: #include \"{inc}\"")
    elif not unknown:
        print("layers respected: " + " < ".join(f for f in LAYERS if f in folders))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
