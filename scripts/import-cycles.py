#!/usr/bin/env python3
"""Import cycles between the modules of the library and of the application above it (issue 21): a
module of src/ or of the harness validation/src/ (the binary's `validate`; its file, tests left out) depends on another when it names it as `crate::a::b` or `super::b`; parent and child (mod.rs
and its files) are one unit's inside and not counted as a cycle. Prints every strongly connected
component of more than one module and exits 1 if there is one; exits 0 and prints nothing when
the graph is acyclic. Usage: scripts/import-cycles.py [SRC_DIR]"""
import glob
import re
import sys

src = sys.argv[1] if len(sys.argv) > 1 else "src"


def module(path, root=None, prefix=""):
    root = root or src
    p = prefix + path[len(root) + 1:-3]
    if p.endswith("/mod"):
        p = p[:-4]
    return p.replace("/", "::")


mods = {module(f): f for f in glob.glob(f"{src}/**/*.rs", recursive=True)
        if not f.endswith("main.rs") and not f.endswith("/tests.rs") and not f.startswith(f"{src}/cli")}
# The harness is the binary's `validate` module (`#[path]` in src/main.rs), beside analyze and bench.
harness = "validation/src"
mods.update({module(f, harness, "validate/"): f for f in glob.glob(f"{harness}/**/*.rs", recursive=True)
             if not f.endswith("tests.rs")})
edges = {m: set() for m in mods}
for m, f in mods.items():
    text = open(f, encoding="utf-8").read()
    cut = text.find("#[cfg(test)]")
    if cut >= 0:
        text = text[:cut]
    text = re.sub(r"//.*", "", text)
    parent = "::".join(m.split("::")[:-1])
    refs = [r.split("::") for r in re.findall(r"crate::([a-z_]+(?:::[a-z_]+)*)", text)]
    refs += [(parent.split("::") if parent else []) + [r] for r in re.findall(r"super::([a-z_]+)", text)]
    for parts in refs:
        for k in range(len(parts), 0, -1):
            cand = "::".join(parts[:k])
            if cand in mods:
                # A module's own parent or child is not a dependency between siblings.
                if cand != m and not cand.startswith(m + "::") and not m.startswith(cand + "::"):
                    edges[m].add(cand)
                break

index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]
sys.setrecursionlimit(10_000)


def connect(v):
    index[v] = low[v] = counter[0]
    counter[0] += 1
    stack.append(v)
    on.add(v)
    for w in edges[v]:
        if w not in index:
            connect(w)
            low[v] = min(low[v], low[w])
        elif w in on:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = stack.pop()
            on.discard(w)
            comp.append(w)
            if w == v:
                break
        if len(comp) > 1:
            found.append(sorted(comp))


for v in sorted(edges):
    if v not in index:
        connect(v)
for comp in found:
    print("cycle:", " <-> ".join(comp))
sys.exit(1 if found else 0)
