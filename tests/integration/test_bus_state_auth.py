"""Own-ship state on the DDS bus is taken only from holders of the control token (issue 18 item 2,
docs/operations.md "Threat model"): the real echotwind with a control token and `echotwin bus
state` processes, on Cyclone DDS pinned to loopback on a domain of this run's own.

- states without a signature (what any participant of the domain can publish) do not move the ship:
  /api/state keeps no position, and each is counted as input refused for source_not_allowed in
  /api/state and /metrics;
- states signed with a wrong token are refused the same way;
- the same states signed with the daemon's token move the ship to the published position.
Skips only when the build has no DDS bus.
"""

import json
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from echotwin_harness import Daemon  # noqa: E402
from test_bus_two_ships import P1, TOKEN, Bus, has_bus, near, ship_config  # noqa: E402


def refused(s):
    return s["input"]["rejected"]["source_not_allowed"]


def main():
    if not has_bus():
        print("SKIP: this build has no DDS bus (Cyclone DDS not found at configure time)")
        return 77
    with tempfile.TemporaryDirectory() as tmp:
        bus = Bus(tmp)
        try:
            with Daemon("--config", ship_config(tmp, "OWN1"), *bus.daemon_args()) as d:
                # 1. Unsigned: 10 states at 5 Hz, every one refused, none moves the ship.
                p = bus.state("OWN1", P1[0], P1[1], 90, "--count", "10", token=None)
                p.wait(30)
                s = d.wait_for(lambda s: refused(s) >= 5, timeout=10, what="unsigned bus states refused")
                time.sleep(0.5)
                s = d.state()
                assert s["lat_deg"] is None and s["heading_deg"] is None, (s["lat_deg"], s["heading_deg"])
                assert s["input"]["accepted"] == 0, s["input"]
                m = d.metrics()
                assert m['echotwin_input_rejected_total{reason="source_not_allowed"}'] == refused(s), m
                unsigned = refused(s)
                # 2. Signed with a wrong token: refused the same way.
                p = bus.state("OWN1", P1[0], P1[1], 90, "--count", "10", token="guessed-token")
                p.wait(30)
                d.wait_for(lambda s: refused(s) >= unsigned + 5, timeout=10, what="wrongly signed bus states refused")
                s = d.state()
                assert s["lat_deg"] is None, s["lat_deg"]
                # 3. Signed with the daemon's token: taken.
                bus.state("OWN1", P1[0], P1[1], 90)
                s = d.wait_for(lambda s: near(s, P1) and s["heading_deg"] == 90.0, timeout=15,
                               what="OWN1 at P1 from signed bus states")
                print("bus states: %d unsigned and %d wrongly signed refused, signed ones moved the ship to %.4f %.4f"
                      % (unsigned, refused(s) - unsigned, s["lat_deg"], s["lon_deg"]))
                log = d.log.decode(errors="replace")
                assert "not authenticated" in log, log[-2000:]
        finally:
            bus.stop()
    print("test_bus_state_auth: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
