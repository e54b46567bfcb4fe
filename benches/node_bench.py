"""Node bench (a measurement, not a test): CPU use at the defaults, publication lateness at real
time, and the fastest `realtime_factor: 0` rate with one subscriber.

Run it through benches/node.sh (a private loopback-only network namespace, release build):

    bash benches/node.sh            # prints the figures

1. Real time, defaults, 30 s of simulated time, one Cyclone DDS subscriber on `vibration`;
   a crack change (0 -> 1.2 mm on the `crack_depth` topic) at 15 s. Reported: the node's CPU
   time over the run (utime + stime from /proc/PID/stat) as a share of one core; the node's
   own publication lateness against each message's deadline (median, p99, max: its stop
   summary); the end-to-end lateness at the subscriber (receive time minus the wall-clock
   instant the batch's last sample was due, stamp + 9.95 ms); the longest chunk compute.
2. `realtime_factor: 0` with one reliable subscriber on `vibration`, 60 s of simulated time:
   simulated seconds per wall second.
"""

import os
import re
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "peers"))

from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.internal import InvalidSample  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from node_types import BEST_EFFORT, RELIABLE, Float64, VibrationBatch, nanos  # noqa: E402

BINARY = Path(os.environ.get("GEARBOX_NODE_BIN", REPO / "target" / "release" / "gearbox_sim"))
TICKS = os.sysconf("SC_CLK_TCK")


def env(domain):
    e = dict(os.environ)
    e.update({"RUST_LOG": "warn,rustdds=error", "ROS_DISTRO": "jazzy", "ROS_DOMAIN_ID": str(domain)})
    return e


def cpu_seconds(pid):
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def summary_line(stderr_text):
    lines = [line for line in stderr_text.splitlines() if "stopping" in line]
    return lines[-1] if lines else "(no summary)"


def stderr_reader(proc, sink):
    for line in proc.stderr:
        sink.append(line)


def real_time(domain=41, duration_s=30.0):
    dp = DomainParticipant(domain)
    rd = DataReader(dp, Topic(dp, "rt/vibration", VibrationBatch), qos=BEST_EFFORT)
    crack = DataWriter(dp, Topic(dp, "rt/crack_depth", Float64), qos=RELIABLE)
    proc = subprocess.Popen(
        [str(BINARY), "--duration-s", str(duration_s)],
        env=env(domain), stderr=subprocess.PIPE, text=True)
    err = []
    threading.Thread(target=stderr_reader, args=(proc, err), daemon=True).start()
    lateness_ms = []
    cpu0 = None
    t_first = None
    crack_sent = False
    while proc.poll() is None:
        for s in rd.take(N=1000):
            if isinstance(s, InvalidSample):
                continue
            now_ns = time.time_ns()
            if t_first is None:
                t_first = time.monotonic()
                cpu0 = cpu_seconds(proc.pid)
            due_ns = nanos(s.header.stamp) + 199 * 50_000
            lateness_ms.append((now_ns - due_ns) * 1e-6)
        if t_first and not crack_sent and time.monotonic() - t_first > duration_s / 2:
            for _ in range(5):
                crack.write(Float64(0.0012))
            crack_sent = True
        try:
            cpu1 = cpu_seconds(proc.pid)
            t1 = time.monotonic()
        except (FileNotFoundError, ProcessLookupError):
            pass
        time.sleep(0.005)
    proc.wait()
    cpu_share = (cpu1 - cpu0) / (t1 - t_first) if t_first else float("nan")
    lateness_ms.sort()
    q = lambda p: lateness_ms[min(len(lateness_ms) - 1, int(p * len(lateness_ms)))]
    print(f"real time, defaults, {duration_s:.0f} s (crack 0 -> 1.2 mm at {duration_s/2:.0f} s):")
    print(f"  node CPU: {100 * cpu_share:.1f} % of one core")
    print(f"  node summary: {summary_line(''.join(err)).split(']: ', 1)[-1]}")
    if lateness_ms:
        print(f"  subscriber end-to-end lateness of {len(lateness_ms)} batches: median {statistics.median(lateness_ms):.2f} ms, "
              f"p99 {q(0.99):.2f} ms, max {lateness_ms[-1]:.2f} ms")


def unpaced(domain=42, duration_s=60.0):
    dp = DomainParticipant(domain)
    rd = DataReader(dp, Topic(dp, "rt/vibration", VibrationBatch), qos=RELIABLE)
    proc = subprocess.Popen(
        [str(BINARY), "--duration-s", str(duration_s), "--ros-args", "-p", "realtime_factor:=0.0"],
        env=env(domain), stderr=subprocess.PIPE, text=True)
    err = []
    threading.Thread(target=stderr_reader, args=(proc, err), daemon=True).start()
    received = 0
    t0 = None
    while proc.poll() is None:
        for s in rd.take(N=1000):
            if not isinstance(s, InvalidSample):
                if t0 is None:
                    t0 = time.monotonic()
                received += 1
        time.sleep(0.002)
    wall = time.monotonic() - t0
    for s in rd.take(N=10000):
        if not isinstance(s, InvalidSample):
            received += 1
    print(f"realtime_factor 0, one reliable subscriber on vibration, {duration_s:.0f} s simulated:")
    print(f"  {duration_s / wall:.1f} x real time ({wall:.2f} s wall from the first batch; "
          f"{received} of {int(duration_s * 100)} batches received)")
    print(f"  node summary: {summary_line(''.join(err)).split(']: ', 1)[-1]}")


if __name__ == "__main__":
    if not BINARY.exists():
        sys.exit(f"{BINARY} missing: cargo build --release --bin gearbox_sim")
    with open("/proc/loadavg") as f:
        print(f"load average before: {f.read().split()[:3]}, {os.cpu_count()} cores")
    real_time()
    unpaced()
