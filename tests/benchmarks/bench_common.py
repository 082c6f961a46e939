"""What the benchmark drivers share: a process's CPU time (and its threads'), and matching each
published command to the first UDP command frame that carries it."""
import os


def _tasks(pid):
    """(name, the time the thread has run so far [s]) of each of a process's threads, from the
    scheduler's account in ns (/proc/PID/task/TID/schedstat): /proc/PID/stat's utime and stime
    come in ticks of 10 ms, a tenth of a percent of a core over a window of 10 s. A thread that
    ended is not counted (the benchmarked nodes keep theirs)."""
    out = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as f:
                name = f.read().strip()
            with open(f"/proc/{pid}/task/{tid}/schedstat") as f:
                out.append((name, int(f.read().split()[0]) * 1e-9))
        except FileNotFoundError:  # ended meanwhile
            continue
    return out


def cpu_seconds(pid):
    """CPU time of a process's threads so far [s]."""
    return sum(seconds for _, seconds in _tasks(pid))


def thread_cpu_seconds(pid):
    """CPU time so far [s] of each of a process's threads, summed by thread name."""
    out = {}
    for name, seconds in _tasks(pid):
        out[name] = out.get(name, 0.0) + seconds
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
