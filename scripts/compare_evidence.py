#!/usr/bin/env python3
"""Compares the SELF_EVIDENCE streams of two LCM logs (a live run and its replay).

    python3 scripts/compare_evidence.py live.lcm replayed.lcm

Needs PyPI's lcm (`pip install lcm`); the message types are generated from lcmtypes/*.lcm
with its lcm-gen into a temporary directory. Prints how many messages there are, how many
are equal bit for bit (the n-th of one log against the n-th of the other), the first frame
that differs, and each log's verdict. Exit status: 0 if both logs end with the same verdict.
"""

import os
import subprocess
import sys
import tempfile

import lcm

VERDICTS = {0: "undecided", 1: "self", 2: "other"}


def self_evidence_type(out):
    """selfother.self_evidence_t, generated into `out` by PyPI lcm's lcm-gen from lcmtypes/."""
    schemas = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lcmtypes")
    files = sorted(
        os.path.join(schemas, f) for f in os.listdir(schemas) if f.endswith(".lcm")
    )
    gen = "import sys, lcm; sys.argv[0] = 'lcm-gen'; lcm.run_gen()"
    subprocess.run([sys.executable, "-c", gen, "-p", "--ppath", out, *files], check=True)
    sys.path.insert(0, out)
    from selfother import self_evidence_t

    return self_evidence_t


def evidence(path):
    return [e.data for e in lcm.EventLog(path, "r") if e.channel == "SELF_EVIDENCE"]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with tempfile.TemporaryDirectory(prefix="selfother-lcmtypes-") as out:
        sys.exit(compare(self_evidence_type(out), sys.argv[1], sys.argv[2]))


def compare(t, path_a, path_b):
    a, b = evidence(path_a), evidence(path_b)
    same = sum(x == y for x, y in zip(a, b))
    print(f"SELF_EVIDENCE: {len(a)} and {len(b)} messages, {same} of {max(len(a), len(b))} bit for bit")
    differ = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
    if differ is not None:
        x, y = t.decode(a[differ]), t.decode(b[differ])
        print(
            f"first difference: message {differ} (frames {x.header.seq} and {y.header.seq}): "
            f"ln p(cont) {x.ln_p_contingent!r} and {y.ln_p_contingent!r}, "
            f"L {x.log_evidence!r} and {y.log_evidence!r}, p_self {x.p_self!r} and {y.p_self!r}"
        )
    verdicts = []
    for path, log in ((path_a, a), (path_b, b)):
        if not log:
            print(f"{path}: no SELF_EVIDENCE")
            verdicts.append(None)
            continue
        decided = next((t.decode(d) for d in log if t.decode(d).verdict != 0), None)
        last = t.decode(log[-1])
        when = (
            f"decided at frame {decided.header.seq} ({decided.time_to_decision_s:.2f} s)"
            if decided
            else "undecided"
        )
        print(f"{path}: {VERDICTS.get(last.verdict, last.verdict)} ({last.reason}), {when}")
        verdicts.append((last.verdict, last.reason))
    return 0 if verdicts[0] is not None and verdicts[0] == verdicts[1] else 1


if __name__ == "__main__":
    main()
