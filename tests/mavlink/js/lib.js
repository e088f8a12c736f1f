// Shared helpers of the node-mavlink tests: arguments, running Kestrel's tools, parsing bytes with
// node-mavlink (its splitter checks start byte, length and CRC with its own CRC_EXTRA table), and a
// UDP ground station.
'use strict';
const { spawn, execFileSync } = require('child_process');
const dgram = require('dgram');
const fs = require('fs');
const { EventEmitter } = require('events');
const { MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, MavLinkPacketSignature, minimal, common } =
  require('node-mavlink');

const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };

function args() {
  const a = process.argv.slice(2);
  const out = {};
  for (let i = 0; i < a.length; i += 2) out[a[i].replace(/^--/, '')] = a[i + 1];
  fs.mkdirSync(out.work, { recursive: true });
  return out;
}

let failures = 0;
function check(cond, what) {
  if (!cond) {
    failures++;
    console.error('FAIL: ' + what);
  }
}
function finish(name) {
  if (failures) {
    console.error(`${name}: ${failures} check(s) failed`);
    process.exit(1);
  }
  console.log(`${name}: all checks passed`);
  process.exit(0);
}

/** Packets node-mavlink finds in `buf`, and its splitter (invalidPackages, unknownPackagesCount). */
function parseBuffer(buf) {
  return new Promise((resolve) => {
    const splitter = new MavLinkPacketSplitter();
    const parser = new MavLinkPacketParser();
    const packets = [];
    splitter.pipe(parser);
    parser.on('data', (p) => packets.push(p));
    parser.on('end', () => resolve({ packets, splitter }));
    splitter.end(buf);
  });
}

/** The message in a packet as { snake_case_field: value } (BigInt as Number, strings without NULs). */
function decodeFields(packet) {
  const cls = REGISTRY[packet.header.msgid];
  if (!cls) return null;
  const data = packet.protocol.data(packet.payload, cls);
  const out = {};
  for (const f of cls.FIELDS) {
    let v = data[f.name];
    if (typeof v === 'bigint') v = Number(v);
    if (Array.isArray(v)) v = v.map((x) => (typeof x === 'bigint' ? Number(x) : x));
    if (typeof v === 'string') v = v.replace(/\0+$/, '');
    out[f.source] = v;
  }
  return out;
}

/** A ground station on UDP talking to 127.0.0.1:port: messages by name as events, send(msg). */
class Station extends EventEmitter {
  constructor(port, { sysid = 255, compid = 190 } = {}) {
    super();
    this.port = port;
    this.protocol = new MavLinkProtocolV2(sysid, compid);
    this.seq = 0;
    this.sock = dgram.createSocket('udp4');
    this.sock.on('message', (buf) => this._datagram(buf));
    this.last = {};
  }
  async _datagram(buf) {
    const { packets } = await parseBuffer(buf);
    for (const p of packets) {
      const cls = REGISTRY[p.header.msgid];
      if (!cls) continue;
      const m = p.protocol.data(p.payload, cls);
      this.last[cls.MSG_NAME] = m;
      this.emit(cls.MSG_NAME, m, p);
      this.emit('any', cls.MSG_NAME, m, p);
    }
  }
  send(msg) {
    const buf = this.protocol.serialize(msg, this.seq++ & 255);
    this.sock.send(buf, this.port, '127.0.0.1');
  }
  raw(buf) {
    this.sock.send(buf, this.port, '127.0.0.1');
  }
  /** The next `name` message satisfying `pred`, within `timeout_ms`. */
  wait(name, pred = () => true, timeout_ms = 20000) {
    return new Promise((resolve, reject) => {
      const t = setTimeout(() => {
        this.removeListener(name, on);
        reject(new Error(`timed out waiting for ${name}`));
      }, timeout_ms);
      const on = (m) => {
        if (!pred(m)) return;
        clearTimeout(t);
        this.removeListener(name, on);
        resolve(m);
      };
      this.on(name, on);
    });
  }
  close() {
    this.sock.close();
  }
}

/** Starts `kestrel sim serve ...` and resolves with { proc, ready } once it printed its ready line. */
function startSim(kestrel, extra) {
  return new Promise((resolve, reject) => {
    const proc = spawn(kestrel, ['sim', 'serve', ...extra], { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '';
    let err = '';
    proc.stderr.on('data', (d) => (err += d));
    proc.stdout.on('data', (d) => {
      out += d;
      const nl = out.indexOf('\n');
      if (nl >= 0) resolve({ proc, ready: JSON.parse(out.slice(0, nl)), stderr: () => err });
    });
    proc.on('exit', (code) => reject(new Error(`kestrel sim serve exited with ${code}: ${err}`)));
  });
}

module.exports = { REGISTRY, MavLinkProtocolV2, MavLinkPacketSignature, common, minimal, args, check, finish,
                   parseBuffer, decodeFields, Station, startSim, execFileSync };
