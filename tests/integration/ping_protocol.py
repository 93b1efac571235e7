"""An independent Ping-protocol reader, written from docs/protocol.md ("Echogram"), not from the C++.

Frames: 'B' 'R', u16 payload length, u16 id, u8 src, u8 dst, payload, u16 checksum = sum of all
preceding bytes mod 65536; little-endian.
"""

import socket
import struct
import time

PROFILE = 1300
PROFILE6 = 1308
PING_INFO = 30100
ACK, NACK, ASCII, DEVICE_INFO, PROTOCOL_VERSION, GENERAL_REQUEST = 1, 2, 3, 4, 5, 6
SET_RANGE, SET_PING_INTERVAL, SET_GAIN, SET_PING_ENABLE = 1001, 1004, 1005, 1006


def frame(msg_id, payload=b"", src=0, dst=1):
    head = b"BR" + struct.pack("<HHBB", len(payload), msg_id, src, dst) + payload
    return head + struct.pack("<H", sum(head) & 0xFFFF)


class Reader:
    """Pulls whole frames out of a TCP stream; counts what does not frame."""

    def __init__(self, sock):
        self.sock = sock
        self.buf = b""
        self.bad_checksums = 0
        self.skipped = 0

    def next(self, timeout=10.0):
        deadline = time.time() + timeout
        while True:
            i = self.buf.find(b"BR")
            if i > 0:
                self.skipped += i
                self.buf = self.buf[i:]
            if len(self.buf) >= 8 and self.buf[:2] == b"BR":
                length, msg_id, src, dst = struct.unpack_from("<HHBB", self.buf, 2)
                if len(self.buf) >= 10 + length:
                    body = self.buf[:8 + length]
                    (cs,) = struct.unpack_from("<H", self.buf, 8 + length)
                    if cs != sum(body) & 0xFFFF:
                        self.bad_checksums += 1
                        self.buf = self.buf[1:]
                        continue
                    self.buf = self.buf[10 + length:]
                    return msg_id, src, dst, body[8:]
            left = deadline - time.time()
            if left <= 0:
                raise TimeoutError("no frame")
            self.sock.settimeout(left)
            data = self.sock.recv(65536)
            if not data:
                raise ConnectionError("closed")
            self.buf += data

    def next_of(self, wanted, timeout=10.0):
        deadline = time.time() + timeout
        while True:
            if time.time() > deadline:
                raise TimeoutError("none of %s within %.1f s" % (sorted(wanted), timeout))
            f = self.next(max(0.01, deadline - time.time()))
            if f[0] in wanted:
                return f


def profile(p):
    d = dict(zip(("distance_mm", "confidence_pct", "transmit_duration_us", "ping_number", "scan_start_mm",
                  "scan_length_mm", "gain_setting"), struct.unpack_from("<IHHIIII", p, 0)))
    off = struct.calcsize("<IHHIIII")
    (n,) = struct.unpack_from("<H", p, off)
    d["samples"] = list(p[off + 2:off + 2 + n])
    assert len(d["samples"]) == n
    return d


def profile6(p):
    names = ("ping_number", "start_mm", "length_mm", "start_ping_hz", "end_ping_hz", "adc_sample_hz",
             "timestamp_msec", "spare2", "pulse_duration_sec", "analog_gain", "max_pwr_db", "min_pwr_db",
             "this_ping_depth_m", "smooth_depth_m", "fspare2", "ping_depth_measurement_confidence", "gain_index",
             "decimation", "smoothed_depth_measurement_confidence", "num_results")
    fmt = "<8I7f4BH"
    d = dict(zip(names, struct.unpack_from(fmt, p, 0)))
    off = struct.calcsize(fmt)
    d["pwr_results"] = list(struct.unpack_from("<%dH" % d["num_results"], p, off))
    return d


def ping_info(p):
    names = ("ping_number", "ship_index", "channel", "flags", "reserved", "t_s", "lat_deg", "lon_deg",
             "heading_deg", "roll_deg", "pitch_deg", "heave_m", "frequency_hz", "sound_speed_mps",
             "transducer_draft_m", "range_m", "shift_m", "depth_below_transducer_m")
    fmt = "<I4B3d10f"
    d = dict(zip(names, struct.unpack_from(fmt, p, 0)))
    off = struct.calcsize(fmt)
    n = p[off]
    d["sediment"] = p[off + 1:off + 1 + n].decode("ascii")
    return d


def connect(port, timeout=5):
    return socket.create_connection(("127.0.0.1", port), timeout=timeout)


class BytesSocket:
    """A socket-like view of bytes already read (a file of frames), for Reader."""

    def __init__(self, data):
        self.data = data

    def settimeout(self, _):
        pass

    def recv(self, n):
        out, self.data = self.data[:n], self.data[n:]
        return out


def ping_infos(frame_bytes, whole=True):
    """Every echotwin_ping_info (30100) in a Ping-protocol byte stream, in order. whole: the
    stream must frame from end to end (no bad checksum, nothing skipped); a stream cut off while
    frames still came (whole=False) may end inside a frame, which is left out."""
    r = Reader(BytesSocket(frame_bytes))
    out = []
    while True:
        try:
            msg_id, _, _, payload = r.next(timeout=1.0)
        except ConnectionError:
            break
        if msg_id == PING_INFO:
            out.append(ping_info(payload))
    assert r.bad_checksums == 0 and r.skipped == 0, (r.bad_checksums, r.skipped)
    assert not whole or not r.buf, "%d bytes left after the last whole frame" % len(r.buf)
    return out
