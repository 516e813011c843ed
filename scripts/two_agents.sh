#!/usr/bin/env bash
# Two agents at once: `selfother demo --scene mirror+human` at the defaults (or with the
# algorithm parameters of the file CONFIG names) on seeds FIRST..LAST (default 1..10; add
# 1000000 for held-out ones), one line per trial: the
# trial's verdict, the blob held "self" and whether the simulator's truth says it is my
# reflection's hand, and how the other blobs (the person's: not mine, seen for 10 or more
# samples) ended. SELFOTHER=PATH runs that binary instead of building target/release's. Needs
# python3 for the JSON.
set -euo pipefail
cd "$(dirname "$0")/.."
first=${1:-1}
last=${2:-10}
[ -n "${SELFOTHER:-}" ] || cargo build --release --quiet
printf '%-8s %-8s %-20s %s\n' seed verdict "self blob" "person's blobs (other/undecided/self)"
for seed in $(seq "$first" "$last"); do
    out="target/two-agents/$seed"
    "${SELFOTHER:-./target/release/selfother}" demo --scene mirror+human --seed "$seed" \
        ${CONFIG:+--config "$CONFIG"} --out "$out" >/dev/null 2>&1
    python3 - "$seed" "$out/summary.json" <<'PY'
import json, sys
seed, path = sys.argv[1], sys.argv[2]
s = json.load(open(path))
blobs = {b["id"]: b for b in s["blobs"]}
sb = s["self_blob"]
if sb is None:
    me = "none"
else:
    me = f"#{sb} " + {True: "(my reflection)", False: "(NOT mine)", None: "(no truth)"}[blobs[sb]["mine"]]
theirs = [b for b in s["blobs"] if b["mine"] is False and b["samples"] >= 10]
count = lambda v: sum(b["verdict"] == v for b in theirs)
print(f"{seed:<8} {s['verdict']:<8} {me:<20} {count('other')}/{count('undecided')}/{count('self')}")
PY
done
