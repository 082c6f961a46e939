"""What the benchmark drivers share: a process's CPU time (and its threads'), and matching each
published command to the first UDP command frame that carries it."""
import os


def cpu_seconds(pid):
    """User + system CPU time of a process so far [s]."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def thread_cpu_seconds(pid):
    """User + system CPU time so far [s] of each of a process's threads, summed by thread name."""
    out = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                head, tail = f.read().rsplit(")", 1)
        except FileNotFoundError:  # ended meanwhile
            continue
        fields = tail.split()
        name = head.split("(", 1)[1]
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / os.sysconf(
            "SC_CLK_TCK")
    return out


def frame_latencies(sent, frames, window=200):
    """[ms] from each (publish time [ns], platform rate) of sent to the first of frames (arrival
    [ns], platform rate), both in time order, with that rate; sorted."""
    out, j = [], 0
    for t_pub, wz in sent:
        while j < len(frames) and frames[j][0] < t_pub:
            j += 1
        for t_frame, platform in frames[j:j + window]:
            if abs(platform - wz) < 1e-12:
                out.append((t_frame - t_pub) * 1e-6)
                break
    return sorted(out)
