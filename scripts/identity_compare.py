#!/usr/bin/env python3
"""Compares two output trees of scripts/identity.sh file by file: byte for byte, except JSON
files, compared as data with their timing fields (wall-clock seconds, speeds) removed."""
import json, os, re, sys

TIMING = ("wall_s", "genesis_s", "test_s", "particle_steps_per_s")

def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in TIMING}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v

def files(root):
    out = set()
    for d, _, fs in os.walk(root):
        for f in fs:
            out.add(os.path.relpath(os.path.join(d, f), root))
    return out

a, b = sys.argv[1], sys.argv[2]
fa, fb = files(a), files(b)
bad = 0
for f in sorted(fa ^ fb):
    print("only in", a if f in fa else b, ":", f); bad += 1
for f in sorted(fa & fb):
    pa, pb = os.path.join(a, f), os.path.join(b, f)
    if f.endswith(".json"):
        same = strip(json.load(open(pa))) == strip(json.load(open(pb)))
    elif f.endswith(".md"):
        # Reports state their wall time ("604 s in all").
        norm = lambda p: re.sub(r"\d+ s in all", "N s in all", open(p).read())
        same = norm(pa) == norm(pb)
    else:
        same = open(pa, "rb").read() == open(pb, "rb").read()
    if not same:
        print("differs:", f); bad += 1
print(f"{len(fa & fb)} files compared, {bad} differences")
sys.exit(1 if bad else 0)
