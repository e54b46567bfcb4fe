"""Memory probes (measurements; tests/peers/test_memory.py runs short versions): one fault at a
time against an otherwise idle node, to tell which fault leaves memory behind. Run through
benches/memory_probe.sh (a private loopback-only namespace, release build):

    bash benches/memory_probe.sh floods --count 8     # 8 input floods, 15 s apart
    bash benches/memory_probe.sh churn --period-s 1 --duration-s 300
    bash benches/memory_probe.sh stalled --duration-s 300

Two figures each time: the node's RSS (what the system sees) and its heap in use, the
`heap_in_use_bytes` of its simulator status on `/diagnostics` (glibc's count of allocated
blocks, so free pages the allocator keeps do not count: growth of it is live data).

`floods`: the node alone, then `--count` floods of benches/soak.py's kind (4 publishers on
`crack_depth` and `load_torque` for 3 s, a third of the values bad); 15 s after each, both
figures.
`stalled`: benches/soak.py's reliable subscriber that stops reading, for `--duration-s`;
both figures every 30 s.
`churn`: a subscriber (its own participant, readers on `imu/data_raw`, `ground_truth` and
`/diagnostics`) joins and leaves every `--period-s`; both figures every `--report-s` with the
number that joined, and the heap's growth per participant between the first report after
`--settle-s` and the last.

To see where the heap goes, run the node under heaptrack (`--node` takes any command, e.g. a
script that execs the binary with heaptrack's LD_PRELOAD), kill it at the same point of two
runs of different lengths and compare them with `heaptrack_print -d`.
"""

import argparse
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import soak  # noqa: E402
from soak import DataReader, DiagnosticArray, DomainParticipant, RELIABLE, Topic  # noqa: E402

DOMAIN = 66


class HeapWatch:
    """Reads the node's `heap_in_use_bytes` from `/diagnostics` (published at 1 Hz)."""

    def __init__(self, domain):
        self.participant = DomainParticipant(domain)
        self.reader = DataReader(self.participant,
                                 Topic(self.participant, "rt/diagnostics", DiagnosticArray),
                                 qos=RELIABLE)

    def values(self, seconds):
        """The values reported over the next `seconds` (at least one: waits up to 30 s more)."""
        found = []
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            found += self._take()
            time.sleep(0.1)
        deadline += 30.0
        while not found and time.monotonic() < deadline:
            found += self._take()
            time.sleep(0.1)
        return found

    def _take(self):
        values = (soak.status_values(sample).get("heap_in_use_bytes")
                  for sample in soak.take(self.reader))
        return [int(value) for value in values if value is not None]

    def median_mib(self, seconds=5.0):
        values = self.values(seconds)
        if not values:
            raise RuntimeError("the node reported no heap_in_use_bytes on /diagnostics")
        return statistics.median(values) / 1048576


def start_node(command, domain):
    return subprocess.Popen([command or str(soak.BINARY)], env=soak.env(domain),
                            stderr=subprocess.DEVNULL)


def flood_figures(node, domain, count, watch, settle_s=15.0, log=print):
    """[(label, RSS MiB, heap MiB)]: idle, then after each of `count` floods."""
    def figure(label):
        rss = soak.rss_kib(node.pid) / 1024
        heap = watch.median_mib()
        log(f"{label:>14}: RSS {rss:6.1f} MiB, heap in use {heap:6.2f} MiB")
        return label, rss, heap
    time.sleep(settle_s)
    figures = [figure("idle")]
    for i in range(count):
        soak.role_process("flood", domain, 3.0).communicate()
        time.sleep(settle_s)
        figures.append(figure(f"after flood {i + 1}"))
    return figures


def periodic_reports(node, duration_s, watch, report_s, counts=dict, log=print):
    """[(s, *counts().values(), RSS MiB, heap MiB)] every `report_s` for `duration_s` (the
    heap is the median of the last 5 s of each period)."""
    t0, reports = time.monotonic(), []
    while time.monotonic() - t0 < duration_s:
        time.sleep(max(0.0, report_s - 5.0))
        heap = watch.median_mib(5.0)
        named = counts()
        report = (round(time.monotonic() - t0), *named.values(),
                  soak.rss_kib(node.pid) / 1024, heap)
        reports.append(report)
        log(f"{report[0]:6d} s: " + "".join(f"{n:5d} {name}, " for name, n in named.items())
            + f"RSS {report[-2]:6.1f} MiB, heap in use {report[-1]:6.2f} MiB")
    return reports


def churn_figures(node, domain, period_s, duration_s, watch, report_s=30.0, settle_s=60.0,
                  log=print):
    """{'reports': [(s, joined, RSS MiB, heap MiB)], 'kib_per_participant', 'churn'}."""
    time.sleep(10)
    stop, churned = threading.Event(), {"joined": 0, "saw_data": 0}
    thread = threading.Thread(target=soak.churn, args=(domain, period_s, stop, churned),
                              daemon=True)
    thread.start()
    try:
        reports = periodic_reports(node, duration_s, watch, report_s,
                                   counts=lambda: {"joined": churned["joined"]}, log=log)
    finally:
        stop.set()
        thread.join()
    settled = [r for r in reports if r[0] >= settle_s]
    per_participant = None
    if len(settled) >= 2 and settled[-1][1] > settled[0][1]:
        per_participant = ((settled[-1][3] - settled[0][3]) * 1024
                           / (settled[-1][1] - settled[0][1]))
        log(f"heap growth: {per_participant:.2f} KiB per participant over "
            f"{settled[-1][1] - settled[0][1]} (from {settled[0][0]} s on)")
    return {"reports": reports, "kib_per_participant": per_participant, "churn": dict(churned)}


def stalled_figures(node, domain, duration_s, watch, report_s=30.0, log=print):
    """[(s, RSS MiB, heap MiB)] with benches/soak.py's reliable subscriber that stops reading
    present (the node renews the publishers whose send window it fills)."""
    time.sleep(10)
    stalled = soak.role_process("stalled", domain)
    try:
        return periodic_reports(node, duration_s, watch, report_s, log=log)
    finally:
        stalled.terminate()
        stalled.wait()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--node", default=None,
                        help="the node's command (default: $GEARBOX_NODE_BIN, as soak.py)")
    sub = parser.add_subparsers(dest="probe", required=True)
    f = sub.add_parser("floods")
    f.add_argument("--count", type=int, default=8)
    c = sub.add_parser("churn")
    c.add_argument("--period-s", type=float, default=1.0)
    c.add_argument("--duration-s", type=float, default=300.0)
    c.add_argument("--report-s", type=float, default=30.0)
    c.add_argument("--settle-s", type=float, default=60.0)
    st = sub.add_parser("stalled")
    st.add_argument("--duration-s", type=float, default=300.0)
    args = parser.parse_args()
    node = start_node(args.node, DOMAIN)
    watch = HeapWatch(DOMAIN)
    try:
        if args.probe == "floods":
            flood_figures(node, DOMAIN, args.count, watch)
        elif args.probe == "stalled":
            stalled_figures(node, DOMAIN, args.duration_s, watch)
        else:
            churn_figures(node, DOMAIN, args.period_s, args.duration_s, watch,
                          report_s=args.report_s, settle_s=args.settle_s)
    finally:
        node.terminate()
        node.wait()


if __name__ == "__main__":
    main()
