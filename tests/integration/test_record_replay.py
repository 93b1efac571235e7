"""Issue 10 item 1 / issue 7 item 7: `echotwin record` and `echotwin replay`.

A live run: `echotwin feed` sends each datagram both to a live echotwind and to `echotwin record`
(feed --to twice: the same bytes to both, so the recording is what the daemon received), while an
independent Ping-protocol reader (ping_protocol.py) collects the daemon's pings. Then the recording
is replayed as fast as possible, again, and at --speed 10.

What is compared, and why:
- The replay is deterministic: the three replays give byte-identical NMEA and echogram output.
- Pings fall on whole multiples of the ping interval on the daemon clock (next_ping_due_s), live
  and replayed alike; a live timer that fires late runs the ping of its scheduled instant. So the
  replay pings at the live ping times: every replay ping has a live ping at the same time (to
  20 ms plus the recording's offset spread: the ping time is on the input clock, estimated from
  receive times that the daemon and the recorder each took for themselves, microseconds apart on an
  idle machine, more when a read waits on a loaded one), and their depths agree to the printed
  precision of DPT (0.01 m; a sample more when the times are not within 2 ms). Ping numbers
  differ: the live daemon pinged before the feed began.
  The replay's ping interval is checked to be the device's (0.5 s on the default 50 m range).
- The recording holds exactly the datagrams sent, with sources, and a plain NMEA log (feed --print)
  replays too, on the clock of its sentence times.
- Bad input: a malformed record file names its line and writes no output; bad arguments print usage.
"""

import calendar
import os
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import echotwin_harness as h  # noqa: E402
import ping_protocol as pp  # noqa: E402

ECHOTWIN = os.path.join(h.BIN, "echotwin")
SEED = "7"
SAMPLES_PER_PING = 1000  # the embedded scene's device.samples_per_ping (core/scene/scene.hpp)


def depth_at(pings, t):
    """The sounding at time t, linear between the replay pings around it (None outside them)."""
    for a, b in zip(pings, pings[1:]):
        if a["t_s"] <= t <= b["t_s"]:
            if not (a["flags"] & 1 and b["flags"] & 1):
                return None
            w = (t - a["t_s"]) / (b["t_s"] - a["t_s"]) if b["t_s"] > a["t_s"] else 0.0
            return a["depth_below_transducer_m"] + w * (b["depth_below_transducer_m"] - a["depth_below_transducer_m"])
    return None


def start_record(out_path, *extra):
    """`echotwin record` on a port of its own (port 0); returns the process and its port."""
    p = subprocess.Popen([ECHOTWIN, "record", "--listen", "udp://127.0.0.1:0", "--out", out_path] + list(extra),
                         stderr=subprocess.PIPE, text=True)
    line = p.stderr.readline()  # "echotwin record: listening on udp://127.0.0.1:PORT", or an error and exit
    if "listening on udp://127.0.0.1:" not in line:
        p.kill()
        raise AssertionError("record did not start: %r" % line)
    return p, int(line.rsplit(":", 1)[1])


def stop_record(p):
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=10)
    return p.returncode, err


def record_headers(path):
    with open(path, encoding="ascii") as f:
        return [l for l in f.read().split("\n") if l.startswith("#@ ")]


def offset_spread_s(heads, sent):
    """max - min over the recording's timed sentences of (sentence time - receive time) (s): the range
    the input clock's offset stays in (core/ship OwnShipTracker: forward at once to a fresher
    sentence, back slowly). RMC carries its date; GGA's time of day is taken on the day nearest its
    receive time, as the tracker does."""
    offsets = []
    for head, line in zip(heads, sent):
        rx = float(head.split()[1][2:])
        f = line.split("*")[0].split(",")
        kind = f[0][3:]
        if kind not in ("GGA", "RMC") or not f[1]:
            continue
        tod = int(f[1][0:2]) * 3600 + int(f[1][2:4]) * 60 + float(f[1][4:])
        if kind == "RMC" and f[9]:
            day = calendar.timegm((2000 + int(f[9][4:6]), int(f[9][2:4]), int(f[9][0:2]), 0, 0, 0))
        else:
            day = (rx - tod + 43200) // 86400 * 86400
        offsets.append(day + tod - rx)
    assert len(offsets) >= 10, offsets
    return max(offsets) - min(offsets)


def replay(*args, timeout=120):
    p = subprocess.run([ECHOTWIN, "replay"] + list(args), capture_output=True, text=True, timeout=timeout)
    return p


class RecordReplay(unittest.TestCase):
    def test_recorded_live_run_replays_to_the_live_soundings(self):
        with tempfile.TemporaryDirectory() as tmp:
            rec_path = os.path.join(tmp, "run.rec")
            plain_path = os.path.join(tmp, "run.nmea")
            with h.Daemon("--seed", SEED) as d:
                rec, rec_port = start_record(rec_path)
                try:
                    live = []
                    stop = threading.Event()
                    reader = pp.Reader(d.connect_echogram())

                    def collect():
                        while not stop.is_set():
                            try:
                                msg_id, _, _, payload = reader.next(timeout=0.5)
                            except (TimeoutError, socket.timeout):
                                continue
                            if msg_id == pp.PING_INFO:
                                live.append(pp.ping_info(payload))

                    t = threading.Thread(target=collect, daemon=True)
                    t.start()
                    with open(plain_path, "wb") as plain:
                        feed = subprocess.run([ECHOTWIN, "feed", "--to", "udp://127.0.0.1:%d" % d.udp_port,
                                               "--to", "udp://127.0.0.1:%d" % rec_port, "--rate-hz", "2",
                                               "--duration-s", "8", "--print"],
                                              stdout=plain, stderr=subprocess.DEVNULL, timeout=60)
                    self.assertEqual(feed.returncode, 0)
                    with open(plain_path, encoding="ascii") as f:
                        sent = [l for l in f.read().split("\n") if l]
                    # Both received every datagram (one sentence each) before the run is cut.
                    d.wait_for(lambda s: s["input"]["datagrams"] >= len(sent), what="the daemon's datagrams")
                    deadline = time.time() + 10
                    while len(record_headers(rec_path)) < len(sent) and time.time() < deadline:
                        time.sleep(0.05)
                    # One more live ping after the last datagram, so the live run covers the recording.
                    last_rx = float(record_headers(rec_path)[-1].split()[1][2:])
                    deadline = time.time() + 10
                    while not (live and live[-1]["t_s"] > last_rx + 0.1) and time.time() < deadline:
                        time.sleep(0.05)
                    stop.set()
                    t.join(5)
                finally:
                    rc, err = stop_record(rec)
            self.assertEqual(rc, 0, err)
            self.assertIn("%d datagrams from 1 sources" % len(sent), err)

            # The recording is what was sent, in order, from feed's socket, each with a receive time.
            heads = record_headers(rec_path)
            self.assertEqual(len(heads), len(sent))
            with open(rec_path, encoding="ascii") as f:
                body = [l for l in f.read().split("\n") if l and not l.startswith("#")]
            self.assertEqual(body, sent)
            times = [float(x.split()[1][2:]) for x in heads]
            self.assertEqual(times, sorted(times))
            self.assertEqual(len({x.split()[2] for x in heads}), 1)

            # Replays: as fast as possible, twice, and at 10x; byte-identical.
            outs = []
            for speed in ("asap", "asap", "10"):
                nmea = os.path.join(tmp, "nmea-%d" % len(outs))
                frames = os.path.join(tmp, "frames-%d" % len(outs))
                t0 = time.monotonic()
                p = replay("--input", rec_path, "--nmea-out", nmea, "--frames-out", frames, "--frames-format", "ping",
                           "--seed", SEED, "--speed", speed)
                elapsed = time.monotonic() - t0
                self.assertEqual(p.returncode, 0, p.stderr)
                self.assertIn("%d datagrams (%d sentences accepted, 0 rejected)" % (len(sent), len(sent)), p.stderr)
                with open(nmea, "rb") as f1, open(frames, "rb") as f2:
                    outs.append((f1.read(), f2.read()))
                if speed == "10":
                    # Paced: the recording's span at 10x cannot take less than a tenth of it.
                    self.assertGreaterEqual(elapsed, 0.9 * (times[-1] - times[0]) / 10)
            self.assertEqual(outs[0], outs[1])
            self.assertEqual(outs[0], outs[2])

            replayed = pp.ping_infos(outs[0][1])
            self.assertGreaterEqual(len(replayed), 12)
            self.assertEqual([p["ping_number"] for p in replayed], list(range(1, len(replayed) + 1)))
            gaps = [b["t_s"] - a["t_s"] for a, b in zip(replayed, replayed[1:])]
            # The replay pings on whole multiples of the device's interval (0.5 s on the 50 m range)
            # of its daemon clock (the recording's receive times); a ping's t_s is that instant plus
            # the input clock's offset (docs/protocol.md, docs/operations.md: it follows the newest
            # ship time at once, and falls back slowly), which therefore stays between the least and
            # the greatest (sentence time - receive time) of the recording. So each gap is 0.5 s to
            # within that spread, which is the recorder's receive-time jitter plus the 10 ms of the
            # sentence times: a few ms on an idle machine, tens under load. Over the whole run the
            # offset's change counts once: the mean gap is 0.5 s to within spread / (n - 1).
            spread = offset_spread_s(heads, sent)
            for g in gaps:
                self.assertLessEqual(abs(g - 0.5), spread + 1e-6, "gap %.4f s, offset spread %.4f s" % (g, spread))
            mean_gap = (replayed[-1]["t_s"] - replayed[0]["t_s"]) / (len(replayed) - 1)
            self.assertLessEqual(abs(mean_gap - 0.5), spread / (len(replayed) - 1) + 1e-6, (mean_gap, spread))
            # The NMEA output carries the replay's depths: each tick's DPT is one of the ping depths.
            dpts = [l for l in outs[0][0].decode("ascii").split("\r\n") if l.startswith("$SDDPT,")]
            self.assertGreaterEqual(len(dpts), 6)
            ping_depths = {"%.2f" % p["depth_below_transducer_m"] for p in replayed if p["flags"] & 1}
            for line in dpts:
                self.assertTrue(h.checksum_ok(line), line)
                depth = line.split(",")[1]
                if depth:
                    self.assertIn(depth, ping_depths)

            # Live pings against the replay's: the same ping times, the same depths. The ping time
            # is on the input clock, which the daemon and the recorder each estimate from their own
            # receive times: microseconds apart on an idle machine, but on a loaded one either read
            # may wait, by as much as the recorder's own offset spread shows; so the times agree
            # to 20 ms plus that spread. Pings at the same time (2 ms: 1 cm at the feed's 10 kn)
            # sound the same place: the depths agree to DPT's 0.01 m. Further apart, another
            # place: to one sample (range / samples_per_ping) more, as the plain log's below.
            same_s = 0.02 + spread
            compared = 0
            live_in_span = [p for p in live if replayed[0]["t_s"] - same_s <= p["t_s"] <= replayed[-1]["t_s"] + same_s]
            for p in live_in_span:
                r = min(replayed, key=lambda x: abs(x["t_s"] - p["t_s"]))
                dt = abs(r["t_s"] - p["t_s"])
                self.assertLess(dt, same_s, "live ping %d at %.3f: no replay ping then (nearest %.3f; offset spread %.3f s)" %
                                (p["ping_number"], p["t_s"], r["t_s"], spread))
                if not (p["flags"] & 1 and r["flags"] & 1):
                    continue
                compared += 1
                tol = 0.0100001 if dt < 0.002 else 0.0100001 + p["range_m"] / SAMPLES_PER_PING
                self.assertLessEqual(abs(round(p["depth_below_transducer_m"], 2) - round(r["depth_below_transducer_m"], 2)),
                                     tol, "live ping %d at %.3f: %.4f m, replay %.4f m (%.3f s apart)" %
                                     (p["ping_number"], p["t_s"], p["depth_below_transducer_m"], r["depth_below_transducer_m"], dt))
            # Every replay ping was a live ping too (one may be missing: a live ping still running
            # when the next was due on a loaded machine is skipped, and counted).
            self.assertGreaterEqual(len(live_in_span), len(replayed) - 1, "live %d, replay %d" % (len(live_in_span), len(replayed)))
            self.assertGreaterEqual(compared, 10, "live pings %d, replay pings %d" % (len(live), len(replayed)))

            # The plain log (no receive times) replays on its sentence times, deterministically.
            plain_out = []
            for _ in range(2):
                frames = os.path.join(tmp, "plain-frames-%d" % len(plain_out))
                p = replay("--input", plain_path, "--frames-out", frames, "--frames-format", "ping", "--seed", SEED)
                self.assertEqual(p.returncode, 0, p.stderr)
                with open(frames, "rb") as f:
                    plain_out.append(f.read())
            self.assertEqual(plain_out[0], plain_out[1])
            plain_pings = [p for p in pp.ping_infos(plain_out[0]) if p["flags"] & 1]
            self.assertGreaterEqual(len(plain_pings), 12)
            # The plain log's clock is its sentence times (no receive times: the offset is 0), so
            # its pings fall on whole multiples of the device's 0.5 s of them.
            for p in plain_pings:
                self.assertAlmostEqual(p["t_s"] / 0.5, round(p["t_s"] / 0.5), delta=0.002, msg="plain ping at %.4f" % p["t_s"])
            # The recording's pings fall on multiples of its receive times plus the input clock's
            # offset, within the offset spread of the plain log's instants: tens of ms on a loaded
            # machine, where the feed's sends wake late. A ping at another instant sounds another
            # place (at the feed's 10 kn, 5 cm in 10 ms), and detection picks the leading edge on
            # its own ping's samples: the depth lies between the recording's pings around it to
            # within one sample (range / samples_per_ping), and DPT's 0.01 m.
            for p in plain_pings:
                r = depth_at(replayed, p["t_s"])
                if r is None:
                    continue
                tol = 0.0100001 + p["range_m"] / SAMPLES_PER_PING
                self.assertLessEqual(abs(p["depth_below_transducer_m"] - r), tol,
                                     "plain ping at %.3f: %.4f m, the recording's %.4f m there (offset spread %.3f s)"
                                     % (p["t_s"], p["depth_below_transducer_m"], r, spread))

    def test_iec450_and_binary_datagrams_are_recorded_exactly(self):
        with tempfile.TemporaryDirectory() as tmp:
            rec_path = os.path.join(tmp, "odd.rec")
            rec, port = start_record(rec_path)
            tag = "s:GP0001,c:1765627200"
            hdt = h.sentence("GPHDT,90.0,T")
            datagrams = [
                b"UdPbC\x00\\" + ("%s*%02X" % (tag, h.nmea_checksum(tag))).encode() + b"\\" + hdt.encode(),
                bytes(range(256)),
                h.gga(50.09, -10.12, "120000.00").encode() + h.sentence("GPRMC,120000.00,A,5005.40000,N,01007.20000,W,"
                                                                        "10.0,90.0,131225,,,A").encode() + hdt.encode(),
                h.sentence("GPHDT,91.0,T").replace("\r\n", "\n").encode(),  # bare LF
            ]
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.bind(("127.0.0.1", 0))
                for dg in datagrams:
                    s.sendto(dg, ("127.0.0.1", port))
                src_port = s.getsockname()[1]
                deadline = time.time() + 10
                while len(record_headers(rec_path)) < len(datagrams) and time.time() < deadline:
                    time.sleep(0.05)
            rc, err = stop_record(rec)
            self.assertEqual(rc, 0, err)
            # Read back by the documented rules (docs/protocol.md "Record files"), not by our C++.
            with open(rec_path, encoding="ascii") as f:
                lines = f.read().split("\n")
            self.assertTrue(lines[0].startswith("#echotwin.record/1 listen=udp://127.0.0.1:%d" % port))
            got = []
            i = 1
            while i < len(lines):
                line = lines[i]
                i += 1
                if not line.startswith("#@ "):
                    continue
                words = dict(w.split("=", 1) if "=" in w else (w, True) for w in line[3:].split())
                self.assertEqual(words["src"], "udp://127.0.0.1:%d" % src_port)
                self.assertEqual(words["dst"], "udp://127.0.0.1:%d" % port)
                if "hex" in words:
                    got.append(bytes.fromhex(words["hex"]))
                else:
                    n = int(words["lines"])
                    data = b"".join(l.encode() + b"\r\n" for l in lines[i:i + n])
                    got.append((b"UdPbC\x00" if "iec450" in words else b"") + data)
                    i += n
            self.assertEqual(got, datagrams)
            with open(rec_path, encoding="ascii") as f:
                self.assertIn(" lines=1 iec450", f.read())

            # Replayed, the daemon's ingest takes the -450 and text datagrams and refuses the binary
            # (logged on stderr: stdout holds the NMEA output alone).
            p = replay("--input", rec_path, "--nmea-out", "-")
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertIn("4 datagrams (5 sentences accepted, ", p.stderr)
            self.assertNotIn(" 0 rejected", p.stderr)
            self.assertIn("bad_framing", p.stderr)
            self.assertEqual(p.stdout, "")  # no output tick within these few milliseconds

            # Over two seconds, with the binary datagram between: stdout holds checksummed NMEA only.
            t0 = 1765627200.0
            hand = os.path.join(tmp, "hand.rec")
            with open(hand, "w") as f:
                f.write("#@ t=%.6f lines=1\n%s" % (t0, h.gga(50.09, -10.12, "120000.00")))
                f.write("#@ t=%.6f hex=%s\n" % (t0 + 0.5, bytes(range(256)).hex()))
                f.write("#@ t=%.6f lines=1\n%s" % (t0 + 2.5, h.gga(50.09, -10.12, "120002.50")))
            p = subprocess.run([ECHOTWIN, "replay", "--input", hand, "--nmea-out", "-"], capture_output=True, timeout=60)
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertIn(b"bad_framing", p.stderr)
            out_lines = p.stdout.decode("ascii").split("\r\n")
            self.assertEqual(out_lines[-1], "")
            self.assertGreaterEqual(len(out_lines[:-1]), 8)  # two ticks of DPT DBT DBS DBK
            for l in out_lines[:-1]:
                self.assertTrue(h.checksum_ok(l), l)

    def test_replay_runs_the_configured_ship(self):
        """--config/--ship: the ship's NMEA output set and rate, its source filter and its seed, as
        echotwind would run that ship."""
        with tempfile.TemporaryDirectory() as tmp:
            cfg = os.path.join(tmp, "fleet.json")
            with open(cfg, "w") as f:
                f.write('{"schema": "echotwin.daemon/1", "seed": 5, "ships": ['
                        '{"id": "alpha", "nmea": {"sentences": ["DPT"], "interval_s": 2, "hbt_interval_s": 0}},'
                        '{"id": "bravo", "source_ids": ["GP0002"]}]}')
            t0 = 1765627200.0
            rec = os.path.join(tmp, "run.rec")
            with open(rec, "w") as f:
                for i in range(7):
                    f.write("#@ t=%.6f lines=1\n%s" % (t0 + i, h.gga(50.09, -10.12, "1200%02d.00" % i)))
            run = lambda *a: subprocess.run([ECHOTWIN, "replay", "--input", rec, "--nmea-out", "-"] + list(a),
                                            capture_output=True, timeout=60)
            alpha = run("--config", cfg, "--ship", "alpha")
            self.assertEqual(alpha.returncode, 0, alpha.stderr)
            lines = [l for l in alpha.stdout.decode().split("\r\n") if l]
            self.assertEqual(len(lines), 3, lines)  # DPT only, every 2 s over 6 s
            self.assertTrue(all(l.startswith("$SDDPT,") and not l.startswith("$SDDPT,,") for l in lines), lines)
            # Ship 1 takes only TAG s:GP0002: these untagged fixes are refused, the depth stays blank.
            bravo = run("--config", cfg, "--ship", "1")
            self.assertEqual(bravo.returncode, 0, bravo.stderr)
            self.assertIn(b"(0 sentences accepted, 7 rejected)", bravo.stderr)
            self.assertIn(b"$SDDPT,,", bravo.stdout)
            self.assertNotIn(b"$SDDPT,1", bravo.stdout)
            nope = run("--config", cfg, "--ship", "zulu")
            self.assertEqual(nope.returncode, 2)
            self.assertIn(b"no ship 'zulu'", nope.stderr)
            self.assertIn(b"0 (alpha) 1 (bravo)", nope.stderr)
            with open(cfg, "w") as f:
                f.write('{"schema": "echotwin.daemon/1", "sead": 1}')
            bad = run("--config", cfg)
            self.assertEqual(bad.returncode, 2)
            self.assertIn(b"/sead: unknown key", bad.stderr)
            self.assertEqual(bad.stdout, b"")

    def test_bad_input_is_named_and_changes_nothing(self):
        with tempfile.TemporaryDirectory() as tmp:
            bad = os.path.join(tmp, "bad.rec")
            with open(bad, "w") as f:
                f.write("#echotwin.record/1\n#@ t=1765627200.0 lines=1\n%s#@ t=soon lines=1\n%s" %
                        (h.hdt(1.0), h.hdt(2.0)))
            out = os.path.join(tmp, "out.nmea")
            p = replay("--input", bad, "--nmea-out", out)
            self.assertEqual(p.returncode, 2)
            self.assertIn("%s:4: t='soon' is not a time in seconds" % bad, p.stderr)
            self.assertFalse(os.path.exists(out))
            # An output that cannot be written: named, and the other output is not left behind.
            good = os.path.join(tmp, "good.rec")
            with open(good, "w") as f:
                f.write("#@ t=1765627200.0 lines=1\n%s" % h.gga(50.09, -10.12))
            p = replay("--input", good, "--nmea-out", out, "--frames-out", os.path.join(tmp, "no", "such", "dir"))
            self.assertEqual(p.returncode, 2)
            self.assertIn("cannot write", p.stderr)
            self.assertFalse(os.path.exists(out))

            untimed = os.path.join(tmp, "untimed.nmea")
            with open(untimed, "w") as f:
                f.write(h.hdt(1.0) + h.hdt(2.0))
            p = replay("--input", untimed, "--nmea-out", out)
            self.assertEqual(p.returncode, 2)
            self.assertIn("%s:1: no receive time" % untimed, p.stderr)
            self.assertFalse(os.path.exists(out))

            for args in (["--input", bad, "--speed", "fast"], ["--input", bad, "--speed", "0"],
                         ["--input", bad, "--frames-format", "png"], ["--nmea-out", out]):
                p = replay(*args)
                self.assertNotEqual(p.returncode, 0, args)
                self.assertIn("Usage", p.stderr, args)
            self.assertFalse(os.path.exists(out))

            rec_out = os.path.join(tmp, "never.rec")
            for listen in ("tcp://127.0.0.1:5000", "udp://127.0.0.1", "udp://127.0.0.1:70000"):
                p = subprocess.run([ECHOTWIN, "record", "--listen", listen, "--out", rec_out],
                                   capture_output=True, text=True, timeout=10)
                self.assertNotEqual(p.returncode, 0, listen)
                self.assertIn("Usage", p.stderr, listen)
            # A port already taken: a clear error, and the file is not created.
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.bind(("127.0.0.1", 0))
                p = subprocess.run([ECHOTWIN, "record", "--listen", "udp://127.0.0.1:%d" % s.getsockname()[1],
                                    "--out", rec_out], capture_output=True, text=True, timeout=10)
            self.assertEqual(p.returncode, 1)
            self.assertIn("cannot listen on udp://127.0.0.1:", p.stderr)
            self.assertFalse(os.path.exists(rec_out))

    def test_recorder_shares_a_multicast_input_with_the_daemon(self):
        """The shore-twin set-up (docs/operations.md): the ship's data on a multicast group, joined on
        loopback by both the daemon and the recorder on the same port."""
        port = h.free_port(socket.SOCK_DGRAM)
        group = "239.192.%d.%d" % (os.getpid() % 250 + 1, port % 250 + 1)
        with tempfile.TemporaryDirectory() as tmp:
            rec_path = os.path.join(tmp, "mc.rec")
            with h.Daemon("--nmea-in", "udp://%s:%d" % (group, port), "--nmea-in-interface", "127.0.0.1") as d:
                rec = subprocess.Popen([ECHOTWIN, "record", "--listen", "udp://%s:%d" % (group, port),
                                        "--interface", "127.0.0.1", "--out", rec_path],
                                       stderr=subprocess.PIPE, text=True)
                try:
                    self.assertIn("listening on udp://%s:%d" % (group, port), rec.stderr.readline())
                    lat, lon = h.to_geo(500.0, 200.0)
                    data = (h.gga(lat, lon) + h.hdt(45.0)).encode()
                    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
                        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton("127.0.0.1"))
                        s.sendto(data, (group, port))
                    d.wait_for(lambda st: st["lat_deg"] is not None and abs(st["lat_deg"] - lat) < 1e-6,
                               what="the position from the group")
                    deadline = time.time() + 10
                    while not record_headers(rec_path) and time.time() < deadline:
                        time.sleep(0.05)
                finally:
                    rc, err = stop_record(rec)
            self.assertEqual(rc, 0, err)
            heads = record_headers(rec_path)
            self.assertEqual(len(heads), 1)
            self.assertIn(" dst=udp://%s:%d lines=2" % (group, port), heads[0])

    def test_record_stops_after_duration(self):
        with tempfile.TemporaryDirectory() as tmp:
            rec_path = os.path.join(tmp, "d.rec")
            rec, port = start_record(rec_path, "--duration-s", "1")
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                s.sendto(h.hdt(5.0).encode(), ("127.0.0.1", port))
            _, err = rec.communicate(timeout=20)
            self.assertEqual(rec.returncode, 0, err)
            self.assertEqual(len(record_headers(rec_path)), 1)
            # SIGTERM stops it as cleanly as SIGINT: exit 0, everything received is in the file.
            rec, port = start_record(rec_path)
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                for i in range(3):
                    s.sendto(h.hdt(float(i)).encode(), ("127.0.0.1", port))
            deadline = time.time() + 10
            while len(record_headers(rec_path)) < 3 and time.time() < deadline:
                time.sleep(0.05)
            rec.send_signal(signal.SIGTERM)
            _, err = rec.communicate(timeout=10)
            self.assertEqual(rec.returncode, 0, err)
            self.assertIn("3 datagrams from 1 sources", err)
            self.assertEqual(len(record_headers(rec_path)), 3)


if __name__ == "__main__":
    unittest.main()
