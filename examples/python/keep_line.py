#!/usr/bin/env python3
"""Keep an agritrain tractor on the straight line Y = 2 m.

A proportional controller on the run's live keys (docs/protocol.md, "Live input and
state"): it reads every row the run publishes on agritrain/run/<name>/state and answers
with a steering angle on agritrain/run/<name>/input/steering,

    psi = kp * (target - Y) - kh * gamma      (clamped to +-limit)

where Y is the tractor's lateral position [m] and gamma its heading [rad]. Needs
`pip install eclipse-zenoh==1.10.2` (the wire of the Rust zenoh 1.10 the simulator uses).
"""

import argparse
import json
import sys
import threading
import time

import zenoh


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--connect", default="tcp/127.0.0.1:7448",
                   help="the run's live endpoint (coordinator --live-listen)")
    p.add_argument("--listen", default=None, metavar="ENDPOINT",
                   help="listen here instead, for a run started with --live-connect")
    p.add_argument("--name", default="live-steer", help="<name> in the live keys")
    p.add_argument("--target", type=float, default=2.0, help="the line Y = target [m]")
    p.add_argument("--kp", type=float, default=0.5, help="gain on the lateral error [rad/m]")
    p.add_argument("--kh", type=float, default=2.0, help="gain on the heading [rad/rad]")
    p.add_argument("--limit", type=float, default=0.4, help="largest |psi| sent [rad]")
    p.add_argument("--idle-exit", type=float, default=None, metavar="SECONDS",
                   help="exit once no state came for this long after the first")
    args = p.parse_args()

    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    if args.listen:
        config.insert_json5("listen/endpoints", json.dumps([args.listen]))
    else:
        config.insert_json5("connect/endpoints", json.dumps([args.connect]))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    publisher = session.declare_publisher(f"agritrain/run/{args.name}/input/steering")
    heard = {"last": None, "rows": 0}
    lock = threading.Lock()

    def on_state(sample: "zenoh.Sample") -> None:
        state = json.loads(sample.payload.to_bytes())
        values = state["values"]
        psi = args.kp * (args.target - values["tractor.y"]) - args.kh * values["tractor.gamma"]
        psi = max(-args.limit, min(args.limit, psi))
        publisher.put(json.dumps({"run": state["run"], "angle": psi}))
        with lock:
            heard["last"] = time.monotonic()
            heard["rows"] += 1

    subscriber = session.declare_subscriber(f"agritrain/run/{args.name}/state", on_state)
    print(f"keep_line: steering agritrain/run/{args.name} towards Y = {args.target} m "
          f"via {args.listen or args.connect}", flush=True)
    try:
        while True:
            time.sleep(0.1)
            with lock:
                last, rows = heard["last"], heard["rows"]
            if args.idle_exit is not None and last is not None \
                    and time.monotonic() - last > args.idle_exit:
                print(f"keep_line: {rows} rows answered; the run is over", flush=True)
                break
    except KeyboardInterrupt:
        pass
    subscriber.undeclare()
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
