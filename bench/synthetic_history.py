#!/usr/bin/env python3
"""Seeded synthetic CI histories for qprio replay, with different failure dynamics.
usage: synthetic_history.py KIND SEED OUT.csv   KIND in streaky, flaky, rare, newheavy"""
import random, sys, math
kind, seed, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rng = random.Random(f"{kind}-{seed}")
cycles = {"streaky": 300, "flaky": 300, "rare": 500, "newheavy": 300}[kind]
tests = {}  # name -> dict(dur, base, streak_left, flaky)
nid = 0
def new_test():
    global nid
    nid += 1
    d = math.exp(rng.gauss(0, 1.5))  # lognormal seconds, median 1 s
    t = dict(dur=d, base=0.0, streak=0, flaky=0.0, age=0)
    if kind == "streaky": t["base"] = rng.choice([0.002, 0.01, 0.03])
    if kind == "flaky":
        t["base"] = 0.005
        t["flaky"] = rng.random() < 0.15 and rng.uniform(0.1, 0.4) or 0.0
    if kind == "rare": t["base"] = 0.0008
    if kind == "newheavy": t["base"] = rng.choice([0.005, 0.02])
    tests[f"t{nid:05d}"] = t
for _ in range({"streaky": 150, "flaky": 150, "rare": 80, "newheavy": 60}[kind]): new_test()
rows = ["cycle,test,verdict,duration"]
for c in range(cycles):
    if kind == "newheavy":
        for _ in range(rng.randint(0, 3)): new_test()
    elif rng.random() < 0.05: new_test()
    names = list(tests)
    run = [n for n in names if rng.random() < 0.7] or names[:1]
    for n in run:
        t = tests[n]
        p = t["base"]
        if kind == "newheavy" and t["age"] < 2: p = 0.35
        if t["streak"] > 0: p = 0.85
        if t["flaky"]: p = max(p, t["flaky"])
        fail = rng.random() < p
        if fail and kind in ("streaky", "newheavy", "rare") and t["streak"] == 0:
            t["streak"] = rng.randint(1, 6)  # a regression lasts a few runs
        elif t["streak"] > 0:
            t["streak"] -= 1
        t["age"] += 1
        dur = t["dur"] * rng.uniform(0.8, 1.25)
        rows.append(f"c{c:04d},{n},{'failed' if fail else 'passed'},{dur:.4f}")
open(out, "w").write("\n".join(rows) + "\n")
