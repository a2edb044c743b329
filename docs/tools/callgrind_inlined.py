#!/usr/bin/env python3
"""Instructions of one function by the functions inlined into it.

callgrind attributes an instruction to its innermost source line only, so
the study's flight (everything inlined into `vsc_core::sim::drive::simulate`)
shows as arithmetic in core::ops. This reads callgrind's per-instruction
counts and asks addr2line (binutils) for each instruction's whole inline
chain, then sums the counts by every frame of the chain: an inclusive
profile of the inlined functions.

    CARGO_PROFILE_RELEASE_DEBUG=line-tables-only CARGO_TARGET_DIR=target-lt \\
        cargo build --release -p alv-pitch-cli
    valgrind --tool=callgrind --dump-instr=yes --compress-pos=no --compress-strings=no \\
        --callgrind-out-file=cg.out target-lt/release/alv-pitch simulate --law dsm --metrics m.json
    python3 docs/tools/callgrind_inlined.py cg.out target-lt/release/alv-pitch \\
        vsc_core::sim::drive::simulate 100001

On a CPU with AVX2 the flight runs in `simulate`'s AVX2 copy: name
`vsc_core::sim::drive::simulate_avx2` as the function, or set
`VSC_DISPATCH=baseline` to profile the baseline copy under `simulate`.

Line tables do not change the code (the instruction count is the same as
the plain release build's). The last argument divides every count (the
steps of the flight, to read instructions a step).
"""
import collections
import re
import subprocess
import sys


def main():
    path, binary, target = sys.argv[1], sys.argv[2], sys.argv[3]
    per = float(sys.argv[4]) if len(sys.argv) > 4 else 1.0
    top = int(sys.argv[5]) if len(sys.argv) > 5 else 60
    counts = collections.Counter()
    inside = False
    for line in open(path):
        if line.startswith("fn="):
            inside = line[3:].rstrip("\n") == target
        elif inside and line.startswith("0x"):
            # "addr line count"; a call's cost line (after "calls=") counts
            # the callee's instructions at the call site: libm's sin, say.
            fields = line.split()
            counts[int(fields[0], 16)] += int(fields[-1])
    addrs = sorted(counts)
    out = subprocess.run(
        ["addr2line", "-i", "-f", "-C", "-a", "-e", binary] + [hex(a) for a in addrs],
        capture_output=True, text=True, check=True,
    ).stdout.splitlines()
    chains, cur, i = {}, None, 0
    while i < len(out):
        if out[i].startswith("0x"):
            cur = int(out[i], 16)
            chains[cur] = []
            i += 1
        else:
            chains[cur].append(out[i])
            i += 2  # the function, then its file:line
    def short(f):
        for _ in range(3):
            f = re.sub(r"<[^<>]*>", "", f)
        return f
    inclusive, own = collections.Counter(), collections.Counter()
    for a, c in counts.items():
        frames = [short(f) for f in chains.get(a, [])]
        for f in dict.fromkeys(frames):
            inclusive[f] += c
        if frames:
            own[frames[0]] += c
    total = sum(counts.values())
    print(f"{target}: {total} instructions ({total / per:.1f} per unit)")
    print(f"{'inclusive':>10} {'own':>8}  inlined function")
    for f, c in inclusive.most_common(top):
        print(f"{c / per:10.1f} {own[f] / per:8.1f}  {f[:140]}")


if __name__ == "__main__":
    main()
