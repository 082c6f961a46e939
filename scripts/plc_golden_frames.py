#!/usr/bin/env python3
"""The golden frames of docs/plc_protocol.md (version 2), made with struct and zlib alone,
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


def command(session, sequence, timestamp, flags, timeout_us, velocity):
    return with_crc(struct.pack("<4sHHIIQII3d", b"ODDC", 2, 60, session, sequence, timestamp,
                                flags, timeout_us, *velocity))


def feedback(session, sequence, echo_session, echo_sequence, timestamp, cycle, status, faults,
             flags, position, velocity, torque, caster):
    return with_crc(struct.pack("<4sHHIIIIQIIII3d3d3dd", b"ODDF", 2, 132, session, sequence,
                                echo_session, echo_sequence, timestamp, cycle, status, faults,
                                flags, *position, *velocity, *torque, caster))


FRAMES = {
    "command": command(0x1A2B3C4D, 0x01020304, 123456789012345, 1, 20000, (1.5, -2.25, 0.125)),
    "feedback": feedback(0x0BADCAFE, 77, 0x1A2B3C4D, 0x01020304, 987654321, 4242, 1, 0, 1,
                         (1.0, 2.0, -3.0), (0.5, -0.5, 0.25), (1.25, -1.5, 0.0), -math.pi / 2),
    "feedback_no_caster": feedback(0x0BADCAFE, 78, 0x1A2B3C4D, 0x01020305, 991654321, 4246, 1,
                                   0, 0, (1.0, 2.0, -3.0), (0.5, -0.5, 0.25), (1.25, -1.5, 0.0),
                                   NAN),
}


def stream():
    """Datagrams as the fuzz target reads them: a length byte (length / 2; bit 7: foreign)."""
    out = b""
    for frame in (FRAMES["command"], FRAMES["feedback"], FRAMES["feedback_no_caster"], b"",
                  FRAMES["feedback"]):
        out += bytes([len(frame) // 2]) + frame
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
