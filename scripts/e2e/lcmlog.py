"""Reads an lcm-logger log (LCM's event log format) and decodes the three channels of the link
(lcm_types/*.lcm), without LCM's Python bindings, which Debian does not package.

Event: sync word 0xEDA1DA01, event number (i64), receipt time [us] (i64), channel length (i32),
data length (i32), channel, data; all big-endian. A message is its type's 8-byte fingerprint and
then its fields in declaration order, big-endian; a string is its length with the NUL (i32),
the bytes and the NUL. Every decoder checks that it used the whole message, so a field added to
a .lcm file without this reader following fails loudly rather than shifting the others."""
import struct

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


class _Reader:
    def __init__(self, data):
        self.data, self.off = data, 8  # after the fingerprint

    def take(self, fmt):
        v = struct.unpack_from(">" + fmt, self.data, self.off)
        self.off += struct.calcsize(">" + fmt)
        return v

    def string(self):
        (n,) = self.take("i")
        s = self.data[self.off:self.off + n - 1].decode()
        self.off += n
        return s

    def done(self, what):
        if self.off != len(self.data):
            raise ValueError(f"{what}: decoded {self.off} of {len(self.data)} bytes: the reader "
                             "does not match lcm_types/")


def axis_command(data):
    r = _Reader(data)
    utime, mono, session, seq = r.take("4q")
    left, right, platform = r.take("3d")
    (flags,) = r.take("i")
    r.done("axis_command_t")
    return dict(utime=utime, monotonic_ns=mono, session=session, sequence=seq,
                rates=(left, right, platform), flags=flags)


def axis_feedback(data):
    r = _Reader(data)
    ints = r.take("8q")
    (latency,) = r.take("d")
    pos, vel, tau = r.take("3d"), r.take("3d"), r.take("3d")
    (caster,) = r.take("d")
    (valid,) = r.take("b")
    status, faults = r.take("2q")
    r.done("axis_feedback_t")
    return dict(utime=ints[0], monotonic_ns=ints[1], plc_session=ints[2], plc_sequence=ints[3],
                echo_session=ints[4], echo_sequence=ints[5], plc_timestamp_ns=ints[6],
                plc_cycle=ints[7], latency_ms=latency, position=pos, velocity=vel, torque=tau,
                caster_angle=caster, caster_valid=bool(valid), status=status, faults=faults)


STATUS_COUNTERS = (
    "frames_sent feedback_received plc_sessions feedback_sequence_gaps feedback_missed_periods "
    "feedback_late feedback_foreign feedback_short feedback_long feedback_bad_magic "
    "feedback_bad_version feedback_bad_length feedback_bad_crc feedback_bad_value "
    "feedback_old_session feedback_duplicate feedback_out_of_order commands_received "
    "command_sessions commands_nonfinite commands_range commands_bad_time commands_expired "
    "commands_duplicate commands_old commands_overwritten stale_periods deadline_misses "
    "receive_capped_periods").split()


def bridge_status(data):
    r = _Reader(data)
    utime, mono = r.take("2q")
    (state,) = r.take("b")
    reason = r.string()
    (realtime,) = r.take("b")
    (priority,) = r.take("i")
    (period,) = r.take("d")
    session, plc_session, plc_status, plc_faults = r.take("4q")
    counters = dict(zip(STATUS_COUNTERS, r.take(f"{len(STATUS_COUNTERS)}q")))
    total, second = r.take("5d"), r.take("5d")
    r.done("bridge_status_t")
    return dict(utime=utime, monotonic_ns=mono, state=state, reason=reason,
                realtime=bool(realtime), priority=priority, period_ms=period, session=session,
                plc_session=plc_session, plc_status=plc_status, plc_faults=plc_faults,
                lateness_total_us=total, lateness_second_us=second, **counters)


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
