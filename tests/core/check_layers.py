#!/usr/bin/env python3
"""Checks core/'s include graph against the layering written in core/README.md.

Reads the #include lines of every file in core/ and folds the files into modules: X.c and
X.h are module X; a header or .inc named X_something belongs to module X (freqresp_batch.h,
polar_coeffs.inc); a .c file without a header of its own (convert.c, stepinfo.c ...) belongs
to the module of the first core header it includes, its own by the house convention. Then:

  - every module is listed in the ```layers block of core/README.md, each after the modules
    it may include (so the allowed graph is a DAG);
  - every include between modules is one the block allows;
  - nothing in core/ includes jansson, libmicrohttpd, SQLite, api/ or server/, or starts a
    thread;
  - every file opens with a comment (after a #! line for scripts).

Prints the module graph (each module and the modules it includes). Exit status 0 when all
holds, 1 otherwise (each violation on a line of its own).

usage: check_layers.py [--graph-only] [SOURCE_DIR]   (default: the checkout holding this file)
"""
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+([<"])([^>"]+)[>"]', re.M)
FORBIDDEN_HEADERS = ("jansson.h", "microhttpd.h", "sqlite3.h")
FORBIDDEN_PREFIXES = ("api/", "server/")
THREAD_START = re.compile(r"\b(pthread_create|thrd_create)\s*\(")


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def modules_of(core_dir, names):
    """Maps each file name of core/ to its module."""
    stems = {os.path.splitext(n)[0] for n in names if n.endswith(".h")}
    owner = {}
    for name in names:
        stem = os.path.splitext(name)[0]
        parent = [s for s in stems if stem.startswith(s + "_")]
        if parent and not name.endswith(".c"):
            owner[name] = max(parent, key=len)
            continue
        if stem in stems:
            owner[name] = stem
            continue
        if name.endswith(".c"):
            for kind, target in INCLUDE.findall(read(os.path.join(core_dir, name))):
                if kind == '"' and target.startswith("core/"):
                    owner[name] = os.path.splitext(os.path.basename(target))[0]
                    break
        owner.setdefault(name, stem)
    # Anything else (a header X_something with no module X) is a module of its own.
    return owner


def layers_block(readme):
    """The ```layers block of core/README.md: [(module, [allowed includes])] in order."""
    m = re.search(r"^```layers\n(.*?)^```", readme, re.M | re.S)
    if m is None:
        return None
    out = []
    for line in m.group(1).splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        name, _, deps = line.partition(":")
        out.append((name.strip(), deps.split()))
    return out


def main(argv):
    graph_only = "--graph-only" in argv
    args = [a for a in argv if a != "--graph-only"]
    root = args[0] if args else os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))))
    core_dir = os.path.join(root, "core")
    names = sorted(n for n in os.listdir(core_dir)
                   if os.path.splitext(n)[1] in (".c", ".h", ".inc", ".py"))
    sources = [n for n in names if not n.endswith(".py")]
    owner = modules_of(core_dir, sources)
    problems = []
    edges = {}
    for name in sources:
        text = read(os.path.join(core_dir, name))
        mod = owner[name]
        edges.setdefault(mod, set())
        for kind, target in INCLUDE.findall(text):
            if target in FORBIDDEN_HEADERS or target.startswith(FORBIDDEN_PREFIXES):
                problems.append("core/%s includes %s (not allowed in core/)" % (name, target))
            if kind == '"' and target.startswith("core/"):
                dep = owner.get(os.path.basename(target))
                if dep is None:
                    problems.append("core/%s includes %s, which is not in core/" %
                                    (name, target))
                elif dep != mod:
                    edges[mod].add(dep)
        if THREAD_START.search(text):
            problems.append("core/%s starts a thread (core has no threads of its own)" % name)
    for name in names:
        lines = read(os.path.join(core_dir, name)).splitlines()
        if name.endswith(".py") and lines and lines[0].startswith("#!"):
            lines = lines[1:]
        first = lines[0] if lines else ""
        opener = ('"""', "#") if name.endswith(".py") else ("/*",)
        if not first.startswith(opener):
            problems.append("core/%s does not open with a comment saying what it is for" % name)

    print("core/ include graph (module: modules it includes)")
    for mod in sorted(edges):
        print("  %-10s %s" % (mod + ":", " ".join(sorted(edges[mod])) or "-"))

    # A cycle in the actual graph, whatever the README says.
    state = {}

    def visit(mod, path):
        state[mod] = 1
        for dep in sorted(edges.get(mod, ())):
            if state.get(dep) == 1:
                cyc = path[path.index(dep):] + [dep]
                problems.append("include cycle: " + " -> ".join(cyc))
            elif dep not in state:
                visit(dep, path + [dep])
        state[mod] = 2

    for mod in sorted(edges):
        if mod not in state:
            visit(mod, [mod])

    if not graph_only:
        layers = layers_block(read(os.path.join(core_dir, "README.md")))
        if layers is None:
            problems.append("core/README.md has no ```layers block")
            layers = []
        seen = set()
        allowed = {}
        for mod, deps in layers:
            for dep in deps:
                if dep not in seen:
                    problems.append("core/README.md: %s may include %s, which is not listed "
                                    "above it" % (mod, dep))
            allowed[mod] = set(deps)
            seen.add(mod)
        for mod in sorted(edges):
            if mod not in allowed:
                problems.append("module %s is not in core/README.md's layers" % mod)
                continue
            for dep in sorted(edges[mod] - allowed[mod]):
                problems.append("%s includes %s, which core/README.md does not allow" %
                                (mod, dep))
        for mod in sorted(set(allowed) - set(edges)):
            problems.append("core/README.md lists %s, which has no file in core/" % mod)

    for p in problems:
        print("check_layers: " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
