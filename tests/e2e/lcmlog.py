"""Reads an lcm-logger log (LCM's event log format) and decodes the three channels of the link
with the types lcm-gen made from lcm_types/*.lcm at build time (the package odd_lcm, in the
devel space's Python path), as the C++ and the Java (lcm-spy) sides do. LCM's own Python
bindings, whose EventLog reads the file format, are not packaged by Debian: the reader of the
format is here.

Event: sync word 0xEDA1DA01, event number (i64), receipt time [us] (i64), channel length (i32),
data length (i32), channel, data; all big-endian. The generated decoders check each message's
type fingerprint, so a log of other types fails loudly rather than being misread."""
import struct

import odd_lcm

SYNC = 0xEDA1DA01


def events(path):
    """(receipt time [us], channel, data) of every event in the log."""
    with open(path, "rb") as f:
        data = f.read()
    off = 0
    while off + 28 <= len(data):
        sync, _num, utime, clen, dlen = struct.unpack_from(">IqqII", data, off)
        if sync != SYNC:
            raise ValueError(f"{path}: bad sync word at byte {off}")
        off += 28
        channel = data[off:off + clen].decode()
        off += clen
        yield utime, channel, data[off:off + dlen]
        off += dlen


def _fields(m):
    return {k: getattr(m, k) for k in m.__slots__}


def axis_command(data):
    m = _fields(odd_lcm.axis_command_t.decode(data))
    m["rates"] = (m["wheel_left"], m["wheel_right"], m["platform"])
    return m


def axis_feedback(data):
    m = _fields(odd_lcm.axis_feedback_t.decode(data))
    m["caster_valid"] = bool(m["caster_valid"])
    return m


def bridge_status(data):
    m = _fields(odd_lcm.bridge_status_t.decode(data))
    m["realtime"] = bool(m["realtime"])
    return m


DECODERS = {"ODD_AXIS_COMMAND": axis_command, "ODD_AXIS_FEEDBACK": axis_feedback,
            "ODD_BRIDGE_STATUS": bridge_status}


def read(path):
    """{channel: [(receipt time [s], decoded message), ...]} for the link's channels."""
    out = {c: [] for c in DECODERS}
    for utime, channel, data in events(path):
        if channel in DECODERS:
            out[channel].append((utime * 1e-6, DECODERS[channel](data)))
    return out


def rates(log):
    """Messages per second of each channel over its own span."""
    out = {}
    for c, msgs in log.items():
        if len(msgs) >= 2:
            out[c] = (len(msgs) - 1) / (msgs[-1][0] - msgs[0][0])
        else:
            out[c] = 0.0
    return out
