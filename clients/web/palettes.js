// Echogram colour scales (acoustics.md §2.3). Each palette maps a displayed level in dB (the
// engine's displayed Sv, core/echo/engine.hpp) to a colour over a window of floorDb ... floorDb +
// spanDb; below the window is the background colour, so empty water draws as background.
//
// fe800: a Furuno-like 16-colour scale, dark blue water, weak echoes light blue, then green,
//        yellow, orange, red, strongest reddish brown. (The FE-800's exact colours are not
//        published; this follows the Furuno convention described in acoustics.md §2.3.)
// ek500: the Simrad EK500 13-stop scale from echopy's cmaps.py, white (weakest) ... dark brown.

const fe800Stops = [
  [0, 8, 60], [0, 30, 120], [0, 70, 170], [40, 130, 220], [90, 180, 250], [0, 160, 140],
  [0, 190, 60], [110, 220, 0], [200, 230, 0], [255, 230, 0], [255, 180, 0], [255, 120, 0],
  [245, 60, 0], [220, 10, 20], [170, 30, 30], [130, 40, 25],
];

const ek500Stops = [
  [1, 1, 1], [0.6235, 0.6235, 0.6235], [0.3725, 0.3725, 0.3725], [0, 0, 1], [0, 0, 0.5],
  [0, 0.749, 0], [0, 0.5, 0], [1, 1, 0], [1, 0.5, 0], [1, 0, 0.749], [1, 0, 0],
  [0.6509, 0.3255, 0.2353], [0.4705, 0.2353, 0.1568],
].map((c) => c.map((v) => Math.round(v * 255)));

export const palettes = {
  fe800: {
    name: 'FE-800',
    background: [0, 8, 60],
    colours: fe800Stops.slice(1),
    // The bottom line is drawn in a colour that appears nowhere in the scale.
    line: [255, 255, 255],
    marks: [230, 230, 230],
    vrm: [255, 255, 0],  // the depth marker and the event marks: colours no other line uses
    event: [255, 0, 255],
    // The offline renderer's window (core/render/echogram.hpp), 4 dB per colour.
    floorDb: -70,
    spanDb: 60,
  },
  ek500: {
    name: 'EK500',
    background: [255, 255, 255],
    colours: ek500Stops.slice(1),
    line: [0, 0, 0],
    marks: [40, 40, 40],
    vrm: [200, 0, 200],
    event: [0, 120, 255],
    // The same window as the FE-800 scale and the offline renderer (core/render/echogram.hpp:
    // -70 ... -10 dB displayed Sv), 5 dB per colour.
    floorDb: -70,
    spanDb: 60,
  },
};

/// Brightness dims the picture for the bridge at night (day 1, dusk 0.7, night 0.4).
export const brightnessFactor = { day: 1.0, dusk: 0.7, night: 0.4 };

/// A 1024-entry lookup of packed RGBA (little-endian Uint32, as ImageData stores it) over the
/// palette's window, plus the background; level index = floor((db - floorDb) / spanDb * 1024).
export function makeLut(palette, brightness) {
  const k = brightnessFactor[brightness] ?? 1.0;
  const pack = (c) => (255 << 24) | (Math.round(c[2] * k) << 16) | (Math.round(c[1] * k) << 8) | Math.round(c[0] * k);
  const n = palette.colours.length;
  const lut = new Uint32Array(1024);
  for (let i = 0; i < 1024; i++) lut[i] = pack(palette.colours[Math.min(n - 1, Math.floor((i / 1024) * n))]);
  // Colour index of each packed value, to read a level back off the drawn canvas (tests, meter).
  const index = new Map();
  index.set(pack(palette.background) >>> 0, 0);
  palette.colours.forEach((c, i) => index.set(pack(c) >>> 0, i + 1));
  return {
    lut,
    background: pack(palette.background) >>> 0,
    line: pack(palette.line) >>> 0,
    marks: `rgb(${palette.marks.map((v) => Math.round(v * k)).join(',')})`,
    lineCss: `rgb(${palette.line.map((v) => Math.round(v * k)).join(',')})`,
    index,
    floorDb: palette.floorDb,
    spanDb: palette.spanDb,
    steps: n,
  };
}
