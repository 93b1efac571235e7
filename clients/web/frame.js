// Decodes one binary /ws ping frame (docs/protocol.md "Console WebSocket"), little-endian.

const MAGIC = 0x31505445; // "ETP1" read as a little-endian u32

export function decodePing(buf) {
  const v = new DataView(buf);
  if (buf.byteLength < 84 || v.getUint32(0, true) !== MAGIC) return null;
  const headerBytes = v.getUint16(4, true);
  const n = v.getUint32(80, true);
  if (headerBytes < 84 || headerBytes + 2 * n > buf.byteLength) return null;
  const flags = v.getUint8(77);
  // Copy the samples out: the history keeps them, the socket's buffer is not ours to hold.
  const samples = new Int16Array(n);
  for (let i = 0; i < n; i++) samples[i] = v.getInt16(headerBytes + 2 * i, true);
  const depth = v.getFloat32(48, true);
  const trueDepth = v.getFloat32(60, true);
  return {
    version: v.getUint16(6, true),
    number: Number(v.getBigUint64(8, true)),
    t_s: v.getFloat64(16, true),
    frequency_hz: v.getFloat64(24, true),
    range_start_m: v.getFloat32(32, true),
    range_step_m: v.getFloat32(36, true),
    range_m: v.getFloat32(40, true),
    shift_m: v.getFloat32(44, true),
    depth_below_transducer_m: flags & 1 && Number.isFinite(depth) ? depth : null,
    transducer_draft_m: v.getFloat32(52, true),
    keel_below_transducer_m: v.getFloat32(56, true),
    true_depth_below_transducer_m: flags & 4 && Number.isFinite(trueDepth) ? trueDepth : null,
    roll_deg: v.getFloat32(64, true),
    pitch_deg: v.getFloat32(68, true),
    heave_m: v.getFloat32(72, true),
    gain: v.getUint8(76),
    shallow_alarm: (flags & 2) !== 0,
    input_gap: (flags & 8) !== 0, // the ping fell in an input gap: blank, marked on the echogram
    fidelity: v.getUint8(78),
    samples, // hundredths of a dB
  };
}
