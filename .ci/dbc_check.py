"""The committed DBC against `snake decode`: every frame of candump logs decoded by cantools (read with
python-can) and compared signal by signal with `snake decode --json`, encoded back to the same bytes,
and the malformed frames reported by both.

usage: dbc_check.py DBC LOG JSON [LOG JSON ...] --malformed N
The last N frames of the last log are malformed on purpose: both tools must refuse each of them.
"""

import json
import math
import sys

import can
import cantools


def close(a, b):
    """Equal within one unit in the last place (cantools scales by multiplying, snake by dividing)."""
    return a == b or abs(a - b) <= math.ulp(max(abs(a), abs(b)))


def cantools_decode(db, frame_id, data):
    """cantools's signals of a frame, or the error it reports."""
    try:
        message = db.get_message_by_frame_id(frame_id)
    except KeyError:
        return None, f"unknown frame id 0x{frame_id:03X}"
    # A frame may be as short as the DBC's MinLength says, and no shorter.
    min_len = message.dbc.attributes.get("MinLength")
    short_ok = len(data) >= (min_len.value if min_len else message.length)
    try:
        signals = message.decode(data, decode_choices=False, allow_truncated=short_ok, allow_excess=False)
    except cantools.database.DecodeError as e:
        return message, str(e)
    return message, signals


def round_trip(message, signals, data):
    """The bytes cantools encodes from the decoded signals; a short frame's missing signals as 0."""
    full = dict(signals)
    for s in message.signals:
        if not s.multiplexer_ids:
            full.setdefault(s.name, 0)
    encoded = message.encode(full, strict=True)
    return encoded[: len(data)], encoded[len(data):]


def check(db, log, decoded, malformed):
    frames = list(can.CanutilsLogReader(log))
    lines = [json.loads(line) for line in open(decoded)]
    if len(frames) != len(lines):
        sys.exit(f"{log}: python-can reads {len(frames)} frames, snake decode {len(lines)}")
    compared = signals_compared = round_trips = refused = 0
    names = set()
    for i, (frame, snake) in enumerate(zip(frames, lines)):
        data = bytes(frame.data)
        where = f"{log} frame {i} ({frame.arbitration_id:03X}#{data.hex().upper()})"
        if snake["id"] != frame.arbitration_id:
            sys.exit(f"{where}: snake decode reads id {snake['id']:03X}")
        message, ours = cantools_decode(db, frame.arbitration_id, data)
        if i >= len(frames) - malformed:
            if "error" not in snake or not isinstance(ours, str):
                sys.exit(f"{where}: a malformed frame must be refused by both: snake {snake}, cantools {ours}")
            print(f"  malformed {frame.arbitration_id:03X}#{data.hex().upper()}: snake decode: "
                  f"{snake['error']}; cantools: {ours}")
            refused += 1
            continue
        if "error" in snake or isinstance(ours, str) or message is None:
            sys.exit(f"{where}: snake decode {snake.get('error')!r}, cantools {ours!r}")
        if snake["name"] != message.name:
            sys.exit(f"{where}: snake decode calls it {snake['name']}, the DBC {message.name}")
        theirs = snake["signals"]
        if set(theirs) != set(ours):
            sys.exit(f"{where}: signals differ: snake {sorted(theirs)}, cantools {sorted(ours)}")
        for name, value in theirs.items():
            if not close(float(ours[name]), float(value)):
                sys.exit(f"{where}: {name} is {value} in snake decode, {ours[name]} in cantools")
        head, tail = round_trip(message, ours, data)
        if head != data or any(tail):
            sys.exit(f"{where}: cantools encodes it back as {(head + tail).hex().upper()}")
        compared += 1
        signals_compared += len(theirs)
        round_trips += 1
        names.add(message.name.split("_")[0])
    print(f"{log}: {compared} frames ({len(names)} kinds: {', '.join(sorted(names))}), "
          f"{signals_compared} signals equal, {round_trips} encoded back to their bytes, "
          f"{refused} malformed refused by both")


def main():
    args = sys.argv[1:]
    malformed = 0
    if "--malformed" in args:
        k = args.index("--malformed")
        malformed = int(args[k + 1])
        del args[k:k + 2]
    db = cantools.database.load_file(args[0])
    pairs = list(zip(args[1::2], args[2::2]))
    for n, (log, decoded) in enumerate(pairs):
        check(db, log, decoded, malformed if n == len(pairs) - 1 else 0)


main()
