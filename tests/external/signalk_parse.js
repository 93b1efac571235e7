// Parses NMEA 0183 lines with the Signal K project's parser (@signalk/nmea0183-signalk, pinned in
// package-lock.json) and prints one JSON object per line: {"sentence", "delta"} or {"sentence", "error"}.
//
//   node signalk_parse.js tcp://HOST:PORT COUNT TIMEOUT_S   reads a live TCP NMEA stream until COUNT
//                                                           lines of DPT/DBT/DBS/DBK were parsed
//   node signalk_parse.js                                    reads lines from standard input
//
// The parser is created with validateChecksum: true, so a line whose checksum is wrong is an error.
'use strict';

const net = require('net');
const readline = require('readline');
const Parser = require('@signalk/nmea0183-signalk');

const parser = new Parser({ validateChecksum: true });

function parse(line) {
  line = line.trim();
  if (line === '') return null;
  try {
    return { sentence: line, delta: parser.parse(line) };
  } catch (e) {
    return { sentence: line, error: e.message };
  }
}

const [url, countArg, timeoutArg] = process.argv.slice(2);
if (!url) {
  const rl = readline.createInterface({ input: process.stdin });
  rl.on('line', (line) => {
    const r = parse(line);
    if (r) console.log(JSON.stringify(r));
  });
} else {
  const m = /^tcp:\/\/([^:]+):(\d+)$/.exec(url);
  if (!m) {
    console.error(`signalk_parse: '${url}' is not tcp://HOST:PORT`);
    process.exit(2);
  }
  const want = Number(countArg || 8);
  let got = 0;
  const socket = net.connect(Number(m[2]), m[1]);
  const timer = setTimeout(() => {
    console.error(`signalk_parse: only ${got} of ${want} depth sentences in ${timeoutArg || 20} s`);
    process.exit(1);
  }, 1000 * Number(timeoutArg || 20));
  socket.on('error', (e) => {
    console.error(`signalk_parse: ${url}: ${e.message}`);
    process.exit(1);
  });
  const rl = readline.createInterface({ input: socket });
  rl.on('line', (line) => {
    const r = parse(line);
    if (!r) return;
    console.log(JSON.stringify(r));
    if (/^\$..(DPT|DBT|DBS|DBK),/.test(r.sentence) && ++got >= want) {
      clearTimeout(timer);
      socket.destroy();
      process.exit(0);
    }
  });
}
