"""Soak bench (a measurement, not a test): the node at its defaults for a long run under load
and faults, with its memory sampled throughout. Run it through benches/soak.sh (a private
loopback-only network namespace, release build):

    bash benches/soak.sh                      # one hour
    bash benches/soak.sh --duration-s 1200    # 20 minutes

What runs against the node (Cyclone DDS peers, in this process, tests/peers/node_types.py):

- 10 steady subscribers, each its own participant: 3 on `imu/data_raw` and 3 on `vibration`
  (sensor-data QoS), 2 on `ground_truth`, 1 on `/diagnostics`, 1 on `fault_features`
  (reliable); every sample is taken and counted.
- churning subscribers: every `--churn-period-s` a new participant with readers on
  `imu/data_raw`, `ground_truth` and `/diagnostics` joins, reads for half the period and leaves.
- a reliable subscriber that stops reading: a participant whose reliable readers on
  `ground_truth`, `/diagnostics` and `fault_features` (keep all, at most 50 samples) are never
  taken from, present for the whole run.
- input floods: at 1/4 and 3/4 of the run, 4 publishers (own participants) send `crack_depth`
  and `load_torque` at full speed for `--flood-s`, a third of the values bad (NaN, negative,
  beyond any tooth, absurd torques); the valid ones are among a known set.
- a pause: at 1/2 of the run the node gets SIGSTOP for `--pause-s` and SIGCONT after.

Reported: the node's RSS every `--rss-period-s` (VmRSS of /proc/PID/status) with the slope
of a least-squares line over the samples after the warm-up (`--warmup-s`) and the growth from
the first to the last quarter of them; the heap in use the node reports (`heap_in_use_bytes`
of its status, live blocks only) with its slope likewise; the messages each steady subscriber
took per second;
the churning subscribers that saw data; the simulator status's late, dropped and rejected
counts (from the last `/diagnostics`); what the pause did (lateness reported, the backlog
published or skipped, the time until the IMU stamps were back within a batch of the wall
clock); whether the node is alive and still at real time at the end; its stop summary.
`--json FILE` writes the figures as JSON (tests/peers/test_soak.py runs a 2-minute version).
"""

import argparse
import json
import os
import random
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "peers"))

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.internal import InvalidSample  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from node_types import (  # noqa: E402
    BEST_EFFORT,
    RELIABLE,
    XCDR1,
    DiagnosticArray,
    Float64,
    GearboxState,
    GearFaultFeatures,
    Imu,
    VibrationBatch,
    nanos,
)

BINARY = Path(os.environ.get("GEARBOX_NODE_BIN", REPO / "target" / "release" / "gearbox_sim"))

TOPICS = {
    "imu": ("rt/imu/data_raw", Imu, BEST_EFFORT),
    "vibration": ("rt/vibration", VibrationBatch, BEST_EFFORT),
    "ground_truth": ("rt/ground_truth", GearboxState, RELIABLE),
    "diagnostics": ("rt/diagnostics", DiagnosticArray, RELIABLE),
    "fault_features": ("rt/fault_features", GearFaultFeatures, RELIABLE),
}
STEADY = ["imu"] * 3 + ["vibration"] * 3 + ["ground_truth"] * 2 + ["diagnostics", "fault_features"]
# A reader that never takes: reliable, keep all, room for 50 samples; when full it stops
# acknowledging (Cyclone's reader-side flow control), as a hung subscriber does.
STALLED = Qos(
    Policy.Reliability.Reliable(max_blocking_time=1_000_000_000),
    Policy.History.KeepAll,
    Policy.ResourceLimits(max_samples=50, max_instances=1, max_samples_per_instance=50),
    XCDR1,
)
VALID_CRACKS_M = [0.0, 0.0004, 0.0008, 0.0012]
VALID_TORQUES_NM = [40.0, 60.0, 80.0]
BAD_CRACKS_M = [float("nan"), float("inf"), -0.001, 1.5]
BAD_TORQUES_NM = [float("nan"), -5.0, 1e9]


def env(domain):
    e = dict(os.environ)
    e.update({"RUST_LOG": "warn,rustdds=error", "ROS_DISTRO": "jazzy", "ROS_DOMAIN_ID": str(domain)})
    return e


def rss_kib(pid):
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return None


def rss_split_kib(pid):
    """(RssAnon, RssFile) of /proc/PID/status: heap and stacks against mapped files (the
    binary's and libraries' pages, touched once and bounded)."""
    parts = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key = line.split(":")[0]
        if key in ("RssAnon", "RssFile"):
            parts[key] = int(line.split()[1])
    return parts.get("RssAnon"), parts.get("RssFile")


def slope_per_min(points):
    """Least-squares slope of (t_s, value) points, per minute."""
    if len(points) < 3:
        return float("nan")
    ts = [t for t, _ in points]
    vs = [v for _, v in points]
    mt, mv = statistics.fmean(ts), statistics.fmean(vs)
    den = sum((t - mt) ** 2 for t in ts)
    return 60.0 * sum((t - mt) * (v - mv) for t, v in zip(ts, vs)) / den if den else float("nan")


def take(reader):
    return [s for s in reader.take(N=5000) if not isinstance(s, InvalidSample)]


class Steady:
    """The steady subscribers, each on its own participant, taken from in one thread."""

    def __init__(self, domain):
        self.readers = []
        for kind in STEADY:
            topic, cls, qos = TOPICS[kind]
            dp = DomainParticipant(domain)
            self.readers.append((kind, dp, DataReader(dp, Topic(dp, topic, cls), qos=qos)))
        self.counts = [0] * len(self.readers)
        self.latest = {}  # kind -> newest sample
        self.imu_behind_s = []  # (wall time, wall clock minus the newest IMU stamp)
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.loop, daemon=True)

    def loop(self):
        while not self.stop.is_set():
            for i, (kind, _, rd) in enumerate(self.readers):
                got = take(rd)
                if got:
                    with self.lock:
                        self.counts[i] += len(got)
                        self.latest[kind] = got[-1]
                        if kind == "imu":
                            now = time.time()
                            self.imu_behind_s.append((now, now - nanos(got[-1].header.stamp) * 1e-9))
            time.sleep(0.02)

    def snapshot(self):
        with self.lock:
            return list(self.counts), dict(self.latest)


def churn(domain, period_s, stop, result):
    """Participants that join, read for half a period and leave."""
    while not stop.is_set():
        dp = DomainParticipant(domain)
        readers = [DataReader(dp, Topic(dp, TOPICS[k][0], TOPICS[k][1]), qos=TOPICS[k][2])
                   for k in ("imu", "ground_truth", "diagnostics")]
        got = 0
        deadline = time.monotonic() + period_s / 2
        while time.monotonic() < deadline and not stop.is_set():
            got += sum(len(take(rd)) for rd in readers)
            time.sleep(0.05)
        result["joined"] += 1
        result["saw_data"] += got > 0
        del readers
        del dp
        stop.wait(period_s / 2)


def flood(domain, seconds, result):
    """4 publishers at once on both input topics, a third of the values bad."""
    participants = [DomainParticipant(domain) for _ in range(4)]
    writers = [(DataWriter(dp, Topic(dp, "rt/crack_depth", Float64), qos=RELIABLE),
                DataWriter(dp, Topic(dp, "rt/load_torque", Float64), qos=RELIABLE))
               for dp in participants]
    time.sleep(1.0)  # discovery
    rng = random.Random(7)
    sent = {"valid": 0, "bad": 0}

    def hammer(crack, torque):
        end = time.monotonic() + seconds
        k = 0
        while time.monotonic() < end:
            bad = k % 3 == 0
            c = rng.choice(BAD_CRACKS_M if bad else VALID_CRACKS_M)
            t = rng.choice(BAD_TORQUES_NM if bad else VALID_TORQUES_NM)
            crack.write(Float64(c))
            torque.write(Float64(t))
            sent["bad" if bad else "valid"] += 2
            k += 1
            if k % 50 == 0:
                time.sleep(0.001)

    threads = [threading.Thread(target=hammer, args=w) for w in writers]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    # A known final value from one writer, to see that the node still obeys.
    for _ in range(20):
        writers[0][0].write(Float64(0.0008))
        writers[0][1].write(Float64(60.0))
        time.sleep(0.05)
    result.append(sent)
    time.sleep(1.0)
    del writers, participants
    return sent


def status_values(diag):
    sim = [st for st in diag.status if st.name.endswith(": simulator")]
    return {kv.key: kv.value for kv in sim[0].values} if sim else {}


def run(duration_s=3600.0, rss_period_s=10.0, churn_period_s=4.0, flood_s=3.0, pause_s=5.0,
        warmup_s=60.0, domain=61, log=print, stalled_reader=True):
    figures = {"duration_s": duration_s}
    # The node's own diagnostics reader (reliable, taken often) sees the status.
    dp = DomainParticipant(domain)
    diagnostics = DataReader(dp, Topic(dp, "rt/diagnostics", DiagnosticArray), qos=RELIABLE)
    truth = DataReader(dp, Topic(dp, "rt/ground_truth", GearboxState), qos=RELIABLE)
    # Own processes: a Cyclone reader whose keep-all history is full holds up the delivery of
    # every reader of its process, and the floods would starve the subscribers of the GIL.
    stalled = role_process("stalled", domain) if stalled_reader else None
    steady = Steady(domain)
    node = subprocess.Popen([str(BINARY)], env=env(domain), stderr=subprocess.PIPE, text=True)
    stderr = []
    threading.Thread(target=lambda: stderr.extend(node.stderr), daemon=True).start()
    steady.thread.start()
    stop = threading.Event()
    churned = {"joined": 0, "saw_data": 0}
    churner = threading.Thread(target=churn, args=(domain, churn_period_s, stop, churned), daemon=True)
    churner.start()

    t0 = time.monotonic()
    rss = []
    statuses = []  # (t_s, simulator values)
    truths = []
    # The pause comes last (15 s before the end), so the rates and the churn up to it are not
    # mixed with the backlog it leaves; what is delivered after it is measured apart.
    events = {"flood": [duration_s / 4, 5 * duration_s / 8],
              "pause": duration_s - pause_s - 15.0 if pause_s > 0 else None}
    before_pause = {}
    floods = []
    flood_threads = []
    pause = {}
    rss_split = []
    next_rss = 0.0
    alive = True
    while True:
        t = time.monotonic() - t0
        if t >= duration_s:
            break
        if node.poll() is not None:
            alive = False
            break
        if t >= next_rss:
            rss.append((t, rss_kib(node.pid)))
            rss_split.append((t, *rss_split_kib(node.pid)))
            next_rss += rss_period_s
            counts, _ = steady.snapshot()
            heap = statuses[-1][1].get("heap_in_use_bytes") if statuses else None
            heap_text = f"  heap in use {int(heap) / 1048576:6.2f} MiB" if heap else ""
            log(f"t={t:7.1f} s  RSS {rss[-1][1] / 1024:7.1f} MiB{heap_text}  taken {sum(counts)}"
                f" (features {counts[-1]})")
        if events["flood"] and t >= events["flood"][0]:
            events["flood"].pop(0)
            flood_threads.append((t, role_process("flood", domain, flood_s)))
        if events["pause"] is not None and t >= events["pause"]:
            events["pause"] = None
            before = statuses[-1][1] if statuses else {}
            counts_before, _ = steady.snapshot()
            now_t = time.monotonic() - t0
            before_pause = {
                "last_diagnostics_age_s": round(now_t - statuses[-1][0], 2) if statuses else None,
                "last_ground_truth_age_s": round(now_t - truths[-1][0], 2) if truths else None,
                "t_s": now_t, "counts": counts_before, "churn": dict(churned)}
            node.send_signal(signal.SIGSTOP)
            paused_at = time.time()
            time.sleep(pause_s)
            node.send_signal(signal.SIGCONT)
            pause = {"at_s": t, "resumed_wall": time.time(), "paused_wall": paused_at,
                     "status_before": before, "counts_before": counts_before}
        for d in take(diagnostics):
            statuses.append((time.monotonic() - t0, status_values(d)))
        truths.extend((time.monotonic() - t0, s.crack_depth_m, s.load_torque_nm) for s in take(truth))
        time.sleep(0.05)
    end_t = time.monotonic() - t0
    counts, latest = steady.snapshot()
    stop.set()

    # After the pause: lateness reported, backlog and recovery seen at an IMU subscriber.
    if pause:
        resumed = pause["resumed_wall"]
        with steady.lock:
            behind = [(w, b) for w, b in steady.imu_behind_s if w >= resumed]
        recovered = next((w - resumed for w, b in behind if b < 0.05), None)
        counts_now, latest_now = steady.snapshot()
        pause_fig_extra = {
            "steady_samples_after_resume": sum(counts_now) - sum(pause["counts_before"]),
            # The topics whose newest sample at a steady subscriber is stamped after SIGCONT.
            "steady_topics_fresh_after_resume": sorted(
                kind for kind, sample in latest_now.items()
                if nanos(sample.header.stamp) * 1e-9 > resumed),
            "churned_after_resume_saw_data": churned["saw_data"] - before_pause["churn"]["saw_data"],
            "churned_after_resume": churned["joined"] - before_pause["churn"]["joined"],
        }
        after = [v for ts, v in statuses if ts > pause["at_s"] + pause_s + 2.0]
        before = pause["status_before"]
        pause_fig = {
            "at_s": round(pause["at_s"], 1),
            "paused_s": pause_s,
            "imu_back_within_50ms_of_wall_clock_after_s": None if recovered is None else round(recovered, 2),
            "max_imu_behind_after_resume_s": round(max((b for _, b in behind), default=float("nan")), 3),
        }
        pause_fig.update(pause_fig_extra)
        if after and before:
            pause_fig["late_messages_added"] = int(after[0]["late_messages"]) - int(before["late_messages"])
            pause_fig["dropped_messages_added"] = int(after[0]["dropped_messages"]) - int(before["dropped_messages"])
            pause_fig["max_lateness_s_reported"] = float(after[0]["max_lateness_s"])
        figures["pause"] = pause_fig

    # Memory: the slope after the warm-up, and the first vs the last quarter of those samples.
    steady_rss = [(t, v) for t, v in rss if t >= warmup_s and v is not None]
    figures["rss_mib"] = {
        "first": round(rss[0][1] / 1024, 1) if rss else None,
        "after_warmup": round(steady_rss[0][1] / 1024, 1) if steady_rss else None,
        "last": round(rss[-1][1] / 1024, 1) if rss else None,
        "max": round(max(v for _, v in rss) / 1024, 1) if rss else None,
        "slope_kib_per_min_after_warmup": round(slope_per_min(steady_rss), 1),
        "samples": len(rss),
    }
    # The heap in use (the node's status, 1 Hz): live blocks only, so growth here is data
    # kept, not pages the allocator holds.
    heap = [(t, int(v["heap_in_use_bytes"]) / 1024) for t, v in statuses
            if t >= warmup_s and "heap_in_use_bytes" in v]
    if heap:
        figures["heap_in_use_mib"] = {
            "after_warmup": round(heap[0][1] / 1024, 2),
            "last": round(heap[-1][1] / 1024, 2),
            "max": round(max(v for _, v in heap) / 1024, 2),
            "slope_kib_per_min_after_warmup": round(slope_per_min(heap), 2),
        }
    if len(steady_rss) >= 8:
        q = len(steady_rss) // 4
        first_q = statistics.fmean(v for _, v in steady_rss[:q])
        last_q = statistics.fmean(v for _, v in steady_rss[-q:])
        figures["rss_mib"]["growth_first_to_last_quarter"] = round((last_q - first_q) / 1024, 2)
    # Between the events: a flood raises RSS once (its transient heap, partly kept by the
    # allocator in pages it cannot return); what matters for "flat" is the level and slope
    # from one event to the next. Each segment starts `settle_s` after a flood (or at the
    # warm-up) and ends at the next flood or the pause.
    settle_s = 20.0
    flood_starts = [t for t, _ in flood_threads]
    starts = [("warm-up", warmup_s)] + [(f"flood {i + 1}", t + flood_s + settle_s)
                                        for i, t in enumerate(flood_starts)]
    stops = flood_starts + ([pause["at_s"]] if pause else []) + [end_t]
    segments = []
    for after, a in starts:
        b = min((e for e in stops if e > a), default=end_t)
        points = [(t, v) for t, v in rss if a <= t < b and v is not None]
        if len(points) >= 3:
            segments.append({"after": after, "from_s": round(a), "to_s": round(b),
                             "median_mib": round(statistics.median(v for _, v in points) / 1024, 1),
                             "slope_kib_per_min": round(slope_per_min(points), 1)})
    figures["rss_mib"]["segments_between_events"] = segments
    after_floods = [g for g in segments if g["after"].startswith("flood")]
    if len(after_floods) >= 2:
        # The level after the last flood against the level after the first one.
        figures["rss_mib"]["growth_after_first_flood"] = round(
            after_floods[-1]["median_mib"] - after_floods[0]["median_mib"], 1)
    figures["rss_series_mib"] = [(round(t), round(v / 1024, 1)) for t, v in rss]
    steady_split = [(t, a, f) for t, a, f in rss_split if t >= warmup_s and a is not None]
    if steady_split:
        figures["rss_mib"]["anon_after_warmup"] = round(steady_split[0][1] / 1024, 2)
        figures["rss_mib"]["anon_last"] = round(steady_split[-1][1] / 1024, 2)
        figures["rss_mib"]["file_after_warmup"] = round(steady_split[0][2] / 1024, 2)
        figures["rss_mib"]["file_last"] = round(steady_split[-1][2] / 1024, 2)
        figures["rss_mib"]["anon_slope_kib_per_min_after_warmup"] = round(
            slope_per_min([(t, a) for t, a, _ in steady_split]), 1)
    figures["rss_split_series_mib"] = [(round(t), round(a / 1024, 2), round(f / 1024, 2))
                                       for t, a, f in rss_split if a is not None]
    figures["heap_series_mib"] = [(round(t), round(int(v["heap_in_use_bytes"]) / 1048576, 3))
                                  for t, v in statuses[::60] if "heap_in_use_bytes" in v]
    # Rates and churn up to the pause (or the end).
    span_t = before_pause.get("t_s", end_t)
    counts_span = before_pause.get("counts", counts)
    figures["steady_per_s"] = {f"{kind}[{i}]": round(n / span_t, 1)
                               for i, ((kind, _, _), n) in enumerate(zip(steady.readers, counts_span))}
    figures["churn"] = before_pause.get("churn", dict(churned))
    for _, proc in flood_threads:
        out, _ = proc.communicate(timeout=60)
        floods.append(json.loads(out.strip().splitlines()[-1]))
    figures["floods"] = floods
    last = statuses[-1][1] if statuses else {}
    figures["simulator_status"] = {k: last.get(k) for k in [
        "simulated_time_s", "realtime_factor_achieved", "late_messages", "dropped_messages",
        "max_lateness_s", "rejected_inputs", "last_rejection", "integrator_state_finite"]}
    # The stall check: diagnostics and ground truth kept coming until the pause (or the end).
    figures["last_diagnostics_age_s"] = before_pause.get(
        "last_diagnostics_age_s", round(end_t - statuses[-1][0], 2) if statuses else None)
    figures["last_ground_truth_age_s"] = before_pause.get(
        "last_ground_truth_age_s", round(end_t - truths[-1][0], 2) if truths else None)
    # Whatever the floods sent, the labels only ever take values that were valid inputs.
    figures["ground_truth_outside_valid_inputs"] = sum(
        1 for _, c, t in truths if c not in VALID_CRACKS_M or t not in VALID_TORQUES_NM)
    figures["ground_truth_final"] = truths[-1][1:] if truths else None
    figures["max_lateness_s_in_summary"] = None
    figures["node_alive_at_end"] = alive and node.poll() is None
    # Stop it and keep its summary line.
    if node.poll() is None:
        node.send_signal(signal.SIGINT)
        try:
            node.wait(timeout=10)
        except subprocess.TimeoutExpired:
            node.kill()
            node.wait()
    time.sleep(0.2)
    figures["exit_code"] = node.returncode
    summary = [line.strip() for line in stderr if "stopping" in line]
    figures["summary"] = summary[-1] if summary else None
    if figures["summary"] and " max " in figures["summary"]:
        figures["max_lateness_s_in_summary"] = float(
            figures["summary"].split(" max ")[1].split(" us")[0]) * 1e-6
    steady.stop.set()
    if stalled is not None:
        stalled.kill()
        stalled.wait()
    return figures


def role_process(role, domain, seconds=0.0):
    """This file run as the stalled reader or a flood, in its own process."""
    return subprocess.Popen(
        [sys.executable, __file__, "--role", role, "--domain", str(domain), "--flood-s", str(seconds)],
        stdout=subprocess.PIPE, text=True)


def stalled_reader_role(domain):
    dp = DomainParticipant(domain)
    readers = [DataReader(dp, Topic(dp, TOPICS[k][0], TOPICS[k][1]), qos=STALLED)
               for k in ("ground_truth", "diagnostics", "fault_features")]
    while True:  # never reads; killed at the end
        time.sleep(3600)
        del readers


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration-s", type=float, default=3600.0)
    p.add_argument("--rss-period-s", type=float, default=10.0)
    p.add_argument("--churn-period-s", type=float, default=4.0)
    p.add_argument("--flood-s", type=float, default=3.0)
    p.add_argument("--pause-s", type=float, default=5.0)
    p.add_argument("--warmup-s", type=float, default=60.0)
    p.add_argument("--no-stalled-reader", action="store_true",
                   help="leave out the reliable subscriber that stops reading (to compare)")
    p.add_argument("--json", type=Path)
    p.add_argument("--role", choices=["stalled", "flood"], help=argparse.SUPPRESS)
    p.add_argument("--domain", type=int, default=61)
    a = p.parse_args()
    if a.role == "stalled":
        stalled_reader_role(a.domain)
        return
    if a.role == "flood":
        print(json.dumps(flood(a.domain, a.flood_s, [])), flush=True)
        return
    figures = run(a.duration_s, a.rss_period_s, a.churn_period_s, a.flood_s, a.pause_s, a.warmup_s,
                  domain=a.domain, stalled_reader=not a.no_stalled_reader)
    series = {key: figures.pop(key)
              for key in ("rss_series_mib", "rss_split_series_mib", "heap_series_mib")}
    print(json.dumps(figures, indent=2))
    if a.json:
        a.json.write_text(json.dumps({**figures, **series}, indent=2))


if __name__ == "__main__":
    main()
