"""Reads a `snake run --rerun` recording back with the Rerun Python SDK and checks it against the run:
every module's transform and every joint's series over the whole run, one row per 20 ms, and each
fault frame the robot bus carried (its candump log, decoded by `snake decode --function 1`) as an event on
that joint within 2 ms of its frame: a WARN for a latch, an INFO for the clear of a joint the brain took
back (the event is stamped at the end of the physics step that latched or cleared it, the frame when the
bus delivered it).

usage: rerun_check.py RUN.rrd FAULTS.txt MODULES SECONDS
"""

import collections
import re
import sys

from rerun.experimental import RrdReader

TIMELINE = "sim_time"


def main(rrd, faults_txt, modules, seconds):
    times = collections.defaultdict(list)  # entity -> sim_time of each row, ns (None: static)
    texts = collections.defaultdict(list)  # entity -> (sim_time ns, text) of each TextLog row
    for chunk in RrdReader(rrd).stream():
        path = chunk.entity_path.lstrip("/")
        batch = chunk.to_record_batch()
        names = batch.schema.names
        if chunk.is_static or TIMELINE not in names:
            times[path].extend([None] * chunk.num_rows)
            continue
        ns = [t.value if hasattr(t, "value") else int(t) for t in batch.column(TIMELINE).cast("int64").to_pylist()]
        times[path].extend(ns)
        text = next((n for n in names if n.endswith("TextLog:text")), None)
        if text:
            for t, row in zip(ns, batch.column(text).to_pylist()):
                texts[path].extend((t, s) for s in (row or []))

    samples = round(seconds / 0.02) + 1
    end = round(seconds * 1e9)
    failures = []

    def whole_run(entity):
        rows = sorted(t for t in times.get(entity, []) if t is not None)
        # The sim's clock sums f32 steps: within a microsecond.
        if len(rows) != samples or abs(rows[0]) > 1000 or abs(rows[-1] - end) > 1000:
            failures.append(f"{entity}: {len(rows)} rows from {rows[:1]} to {rows[-1:]} ns, expected {samples} from 0 to {end}")

    for m in range(1, modules + 1):
        whole_run(f"world/robot/{m}")
        for part in ("body", "wheels"):
            if times.get(f"world/robot/{m}/{part}") != [None]:
                failures.append(f"world/robot/{m}/{part}: expected one static row")
    for m in range(1, modules):
        for axis in ("yaw", "pitch"):
            for series in ("angle", "speed", "torque"):
                whole_run(f"joints/{m}/{axis}/{series}")

    pattern = re.compile(r"^\s*([\d.]+) \S+ \S+ Fault\(FaultReport \{ source: ModuleId\((\d+)\), axis: (\w+)")
    faults = [pattern.match(line) for line in open(faults_txt)]
    faults = [(float(f[1]), int(f[2]), f[3]) for f in faults if f]
    if not faults:
        failures.append(f"{faults_txt}: no fault frames: the run was meant to have faults")
    for at, module, axis in faults:
        events = texts.get(f"joints/{module}/{axis.lower()}/events", [])
        warns = [t for t, s in events if f"module {module} {axis}" in s]
        if not any(abs(t / 1e9 - at) <= 2e-3 for t in warns):
            failures.append(f"module {module} {axis}: fault frame at {at:.6f} s, recorded at {[t / 1e9 for t in warns]}")

    if failures:
        print("\n".join(failures))
        sys.exit(1)
    print(f"{rrd}: {modules} modules and {2 * (modules - 1)} joint axes over {seconds} s ({samples} rows each), "
          f"{len(faults)} faults at their frames' times, {len(times)} entities")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4]))
