"""A scripted node under test for the scenario bench (test_scenario.py), over Cyclone DDS.

It follows the bench's sim time through the ground truth's stamps (`ground_truth`, 100 Hz)
and publishes, every 0.1 s of that time, a diagnostic_msgs/DiagnosticArray on /diagnostics
(one status, "scripted: crack") and a std_msgs/Bool on /alarm, their level by --mode:

  ok       always OK
  error    always ERROR
  delayed  OK until --delay-s after the truth first reaches --depth-m, then WARN; the first
           WARN goes out at the first truth sample past that instant, not at the next tick
  stop     OK, and nothing at all from truth time --stop-s on

Usage: python scripted_diagnostic_node.py --mode delayed --delay-s 3 --depth-m 0.001
"""

import argparse
import os
import signal
import sys
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.internal import InvalidSample
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

from node_types import (
    BEST_EFFORT,
    RELIABLE,
    Bool,
    DiagnosticArray,
    DiagnosticStatus,
    GearboxState,
    Header,
    KeyValue,
    Time,
)

PERIOD_S = 0.1
OK, WARN, ERROR = 0, 1, 2


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--mode", choices=["ok", "error", "delayed", "stop"], required=True)
    parser.add_argument("--delay-s", type=float, default=0.0)
    parser.add_argument("--depth-m", type=float, default=0.001)
    parser.add_argument("--stop-s", type=float, default=1e9)
    args = parser.parse_args()

    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))

    # The DDS domain of ROS_DOMAIN_ID, as a ROS 2 node would join it.
    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    truth = DataReader(dp, Topic(dp, "rt/ground_truth", GearboxState), qos=BEST_EFFORT)
    diagnostics = DataWriter(dp, Topic(dp, "rt/diagnostics", DiagnosticArray), qos=RELIABLE)
    alarm = DataWriter(dp, Topic(dp, "rt/alarm", Bool), qos=RELIABLE)

    crossing_s = None
    next_tick_s = 0.0
    warned = False
    published = 0
    while not stop:
        samples = [s for s in truth.take(N=1000) if not isinstance(s, InvalidSample)]
        if not samples:
            time.sleep(0.002)
            continue
        for state in samples:
            now_s = state.header.stamp.sec + state.header.stamp.nanosec * 1e-9
            if crossing_s is None and state.crack_depth_m >= args.depth_m:
                crossing_s = now_s
            if args.mode == "stop" and now_s >= args.stop_s:
                continue
            level = {"ok": OK, "error": ERROR, "stop": OK}.get(args.mode)
            if args.mode == "delayed":
                level = WARN if crossing_s is not None and now_s >= crossing_s + args.delay_s else OK
            first_warn = level == WARN and not warned
            if now_s + 1e-9 < next_tick_s and not first_warn:
                continue
            warned = warned or level == WARN
            next_tick_s = now_s + PERIOD_S
            stamp = Time(sec=state.header.stamp.sec, nanosec=state.header.stamp.nanosec)
            status = DiagnosticStatus(
                level=level,
                name="scripted: crack",
                message=args.mode,
                hardware_id="scripted",
                values=[KeyValue(key="truth_depth_m", value=f"{state.crack_depth_m:.6f}")],
            )
            diagnostics.write(DiagnosticArray(header=Header(stamp=stamp, frame_id=""), status=[status]))
            alarm.write(Bool(data=level >= WARN))
            published += 1
    print(f"scripted node ({args.mode}): {published} reports", file=sys.stderr)


if __name__ == "__main__":
    main()
