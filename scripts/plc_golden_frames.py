#!/usr/bin/python3
"""The golden frames of docs/plc_protocol.md (version 3), made with struct and zlib alone,
independently of the C++ codec; tests/test_plc_protocol.cpp pins the codec to these bytes.

  plc_golden_frames.py                 print each frame as a hex dump, as in the document
  plc_golden_frames.py --corpus DIR    write them (and a datagram stream) as libFuzzer seeds
"""
import argparse
import math
import os
import struct
import zlib

NAN = struct.unpack("<d", struct.pack("<Q", 0x7FF8000000000000))[0]


def with_crc(body):
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


VERSION = 3


def command(session, sequence, timestamp, flags, timeout_us, echo_session, echo_sequence,
            velocity):
    return with_crc(struct.pack("<4sHHIIQIIII3d", b"ODDC", VERSION, 68, session, sequence,
                                timestamp, flags, timeout_us, echo_session, echo_sequence,
                                *velocity))


def feedback(session, sequence, echo_session, echo_sequence, timestamp, cycle, status, faults,
             flags, position, velocity, torque, caster):
    return with_crc(struct.pack("<4sHHIIIIQIIII3d3d3dd", b"ODDF", VERSION, 132, session, sequence,
                                echo_session, echo_sequence, timestamp, cycle, status, faults,
                                flags, *position, *velocity, *torque, caster))


FRAMES = {
    "command": command(0x1A2B3C4D, 0x01020304, 123456789012345, 1, 20000, 0x0BADCAFE, 76,
                       (1.5, -2.25, 0.125)),
    "feedback": feedback(0x0BADCAFE, 77, 0x1A2B3C4D, 0x01020304, 987654321, 4242, 1, 0, 1,
                         (1.0, 2.0, -3.0), (0.5, -0.5, 0.25), (1.25, -1.5, 0.0), -math.pi / 2),
    "feedback_no_caster": feedback(0x0BADCAFE, 78, 0x1A2B3C4D, 0x01020305, 991654321, 4246, 1,
                                   0, 0, (1.0, 2.0, -3.0), (0.5, -0.5, 0.25), (1.25, -1.5, 0.0),
                                   NAN),
}


def stream():
    """A script as the fuzz target reads it (tests/fuzz/fuzz_plc_decode.cpp): op bytes, each with
    its payload. Periods with an enabling command (op 3 | 4 | 8: three rate bytes and a reset
    byte), the golden frames as raw datagrams (op 0: a length byte, the bytes), a sealed feedback
    frame echoing the bridge (op 1 | 4: 132 bytes), a sealed command frame (op 2: 68 bytes)."""
    out = b""
    for _ in range(5):
        out += bytes([3 | 4 | 8, 140, 120, 129, 0])
    for frame in (FRAMES["command"], FRAMES["feedback"], FRAMES["feedback_no_caster"], b""):
        out += bytes([0, len(frame)]) + frame
    out += bytes([1 | 4]) + FRAMES["feedback"] + bytes([2]) + FRAMES["command"]
    for _ in range(5):
        out += bytes([3 | 4 | 8, 140, 120, 129, 0])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", help="write the frames into this folder as fuzzer seeds")
    args = ap.parse_args()
    if args.corpus:
        os.makedirs(args.corpus, exist_ok=True)
        for name, frame in list(FRAMES.items()) + [("stream", stream())]:
            with open(os.path.join(args.corpus, name), "wb") as f:
                f.write(frame)
        return
    for name, frame in FRAMES.items():
        crc = struct.unpack("<I", frame[-4:])[0]
        print(f"{name}: {len(frame)} bytes, CRC 0x{crc:08X}")
        for i in range(0, len(frame), 16):
            print(f"{i:04x}: " + " ".join(f"{b:02x}" for b in frame[i:i + 16]))


if __name__ == "__main__":
    main()
