#!/usr/bin/env python3
"""Where the joint control tick's instructions go on the Cortex-M4, stage by stage.

Runs the QEMU image one instruction per translation block with an execution log, keeps the
instructions executed inside `snake_qemu::tick` (and what it calls), and charges each to the
innermost `snake_joint` function it was inlined from, via the image's debug info. The counts are
the same ones `.ci/qemu-test.sh` bounds, without a profiler's own code in the image to perturb
inlining.

    python3 firmware/ports/qemu/profile.py [--lines]

Needs qemu-system-arm, binutils (addr2line reads inlined frames) and rustup's llvm-tools.
"""

import collections
import glob
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
IMAGE = os.path.join(HERE, "target/thumbv7em-none-eabihf/release/snake-qemu")
# The policy's functions run millions of instructions before the joint scenario: left out of the
# log, which stays near 100 MB.
SKIP = ("snake_qemu::act", "snake_qemu::cost", "snake_qemu::load", "snake_qemu::goldens", "Dense::",
        "accumulate", "next_element", "take_from_bytes")


def llvm_tool(name):
    found = glob.glob(os.path.expanduser(f"~/.rustup/toolchains/*/lib/rustlib/*/bin/{name}"))
    if not found:
        subprocess.run(["rustup", "component", "add", "llvm-tools"], check=True)
        found = glob.glob(os.path.expanduser(f"~/.rustup/toolchains/*/lib/rustlib/*/bin/{name}"))
    return found[0]


def traced_ranges():
    """Address ranges to log: everything but the policy's functions."""
    out = subprocess.run([llvm_tool("llvm-nm"), "-S", "-C", IMAGE], capture_output=True, text=True, check=True)
    skipped = []
    for line in out.stdout.splitlines():
        parts = line.split(None, 3)
        if len(parts) == 4 and parts[2] in "tT" and any(k in parts[3] for k in SKIP):
            start = int(parts[0], 16)
            skipped.append((start, start + int(parts[1], 16)))
    ranges, cursor = [], 0
    for start, end in sorted(skipped):
        if start > cursor:
            ranges.append(f"0x{cursor:x}..0x{start:x}")
        cursor = max(cursor, end)
    ranges.append(f"0x{cursor:x}..0x100000")
    return ",".join(ranges)


def tick_window():
    """The tick's entry address and the return address of its call."""
    asm = subprocess.run([llvm_tool("llvm-objdump"), "-d", "--demangle", "--no-show-raw-insn", IMAGE],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    entry = ret = None
    for i, line in enumerate(asm):
        if re.match(r"^[0-9a-f]+ <snake_qemu::tick::", line):
            entry = int(line.split()[0], 16)
        if re.search(r"\bbl\s+0x[0-9a-f]+ <snake_qemu::tick::", line):
            ret = int(asm[i + 1].split(":")[0], 16)
    if entry is None or ret is None:
        sys.exit("no out-of-line snake_qemu::tick in the image")
    return entry, ret


def inlined_frames(pcs):
    """For each address, its (function, file:line) frames, innermost first."""
    out = subprocess.run(["addr2line", "-a", "-i", "-f", "-C", "-e", IMAGE] + [hex(p) for p in pcs],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    frames, pc, i = {}, None, 0
    while i < len(out):
        if out[i].startswith("0x"):
            pc = int(out[i], 16)
            frames[pc] = []
            i += 1
            continue
        name = re.sub(r"::h[0-9a-f]{16}", "", out[i]).replace("snake_joint::", "")
        frames[pc].append((name, out[i + 1].rsplit("/", 1)[-1] if i + 1 < len(out) else "?"))
        i += 2
    return frames


def main():
    by_line = "--lines" in sys.argv
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=HERE, check=True)
    entry, ret = tick_window()
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "exec.log")
        run = subprocess.run(
            ["qemu-system-arm", "-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none",
             "-serial", "none", "-semihosting-config", "enable=on,target=native", "-icount", "shift=0",
             "-singlestep", "-d", "exec,nochain", "-dfilter", traced_ranges(), "-D", log, "-kernel", IMAGE],
            capture_output=True, text=True, timeout=600, check=False)
        reported = re.search(r"cost joint tick instructions mean=(\d+)", run.stdout)
        counts, ticks, inside = collections.Counter(), 0, False
        with open(log) as f:
            for line in f:
                m = re.search(r"\[[0-9a-f]+/([0-9a-f]+)/", line)
                if not m:
                    continue
                pc = int(m.group(1), 16)
                if pc == entry:
                    inside, ticks = True, ticks + 1
                elif pc == ret:
                    inside = False
                if inside:
                    counts[pc] += 1
    if not ticks:
        sys.exit("the trace never entered the tick")
    frames = inlined_frames(sorted(counts))
    stages = collections.Counter()
    for pc, n in counts.items():
        joint = [(f, loc) for f, loc in frames.get(pc, []) if not f.startswith(("core::", "<", "micromath"))]
        if not joint:
            stages["(harness)"] += n
            continue
        name, loc = joint[0]
        # Helpers (math, the schedule) are charged with the stage that called them.
        callers = [f for f, _ in joint[1:] if not f.startswith(("math::", "schedule::"))]
        key = f"{name} <- {callers[0]}" if name.startswith(("math::", "schedule::")) and callers else name
        stages[f"{key}  {loc}" if by_line else key] += n
    total = sum(counts.values())
    print(f"{ticks} ticks, {total / ticks:.1f} instructions each in the tick"
          f" (the image reports {reported.group(1) if reported else '?'}, its timer included)")
    for key, n in stages.most_common():
        print(f"{n / ticks:8.1f}  {key}")


if __name__ == "__main__":
    main()
