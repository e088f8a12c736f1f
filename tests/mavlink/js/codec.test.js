// Kestrel's MAVLink codec against node-mavlink, both ways, for every message Kestrel knows:
//  1. frames Kestrel encodes (random field values; again signed) are found by node-mavlink's splitter
//     (its own CRC_EXTRA table and CRC), decode to the same values and carry signatures that match;
//  2. frames node-mavlink encodes (random values; signed ones too) parse in Kestrel to the same values
//     and pass its signature check; a wrong-CRC, a truncated, a malformed and an unknown frame among
//     them are dropped and counted under their kind, the others still parse.
'use strict';
const fs = require('fs');
const path = require('path');
const L = require('./lib');

const a = L.args();
const PASS = 'kestrel interop';
const key = L.MavLinkPacketSignature.key(PASS);

function same(x, y) {
  return JSON.stringify(x) === JSON.stringify(y);
}

async function kestrelToNode() {
  const bin = path.join(a.work, 'kestrel.bin');
  const expected = L.execFileSync(a.tool, ['encode', bin, '--key', PASS]).toString().trim().split('\n').map(JSON.parse);
  const { packets, splitter } = await L.parseBuffer(fs.readFileSync(bin));
  L.check(packets.length === expected.length, `node-mavlink found ${packets.length} of ${expected.length} Kestrel frames`);
  L.check(splitter.invalidPackages === 0, `node-mavlink saw ${splitter.invalidPackages} invalid packets`);
  packets.forEach((p, i) => {
    const e = expected[i];
    if (!e) return;
    L.check(p.header.msgid === e.msgid, `frame ${i}: msgid ${p.header.msgid} != ${e.msgid}`);
    L.check(p.header.sysid === 42 && p.header.compid === 17, `frame ${i}: ids`);
    const got = L.decodeFields(p);
    for (const [k, v] of Object.entries(e.fields))
      L.check(same(got[k], v), `${L.REGISTRY[e.msgid].MSG_NAME}.${k}: node-mavlink ${JSON.stringify(got[k])}, Kestrel ${JSON.stringify(v)}`);
    if (e.signed) {
      L.check(p.signature && p.signature.matches(key), `frame ${i}: Kestrel's signature does not match in node-mavlink`);
      L.check(p.signature && p.signature.linkId === 7, `frame ${i}: link id`);
    } else {
      L.check(!p.signature, `frame ${i}: unexpected signature`);
    }
  });
  return expected.map((e) => e.msgid).filter((id, i, all) => all.indexOf(id) === i);
}

function randomValue(f, rnd) {
  const base = f.type.replace('[]', '');
  const one = () => {
    if (base === 'char') return String.fromCharCode(97 + (rnd() % 26));
    if (base === 'float' || base === 'double') return ((rnd() % 200001) - 100000) / 8;
    const signed = base.startsWith('int');
    const bits = base.includes('64') ? 31 : parseInt(base.replace(/\D/g, ''), 10) || 8;
    const range = Math.min(2 ** bits, 2 ** 31);
    let v = rnd() % range;
    if (signed) v -= range / 2;
    return base.includes('64') ? BigInt(v) : v;
  };
  if (f.type === 'char[]') {
    let s = '';
    const n = rnd() % (f.length + 1);
    for (let i = 0; i < n; i++) s += one();
    return s;
  }
  if (f.length) return Array.from({ length: f.length }, one);
  return one();
}

function expectedFields(cls, msg) {
  const out = {};
  for (const f of cls.FIELDS) {
    let v = msg[f.name];
    if (typeof v === 'bigint') v = Number(v);
    if (Array.isArray(v)) v = v.map(Number);
    out[f.source] = v;
  }
  return out;
}

async function nodeToKestrel(ids) {
  let state = 12345;
  const rnd = () => ((state = (state * 1103515245 + 12345) >>> 0) >>> 8);
  const plain = new L.MavLinkProtocolV2(200, 50);
  const signer = new L.MavLinkProtocolV2(200, 50, L.MavLinkProtocolV2.IFLAG_SIGNED);
  const datagrams = [];
  const expected = [];
  let seq = 0;
  const t0 = Date.UTC(2026, 0, 1);
  for (const signed of [false, true]) {
    for (const id of ids) {
      const cls = L.REGISTRY[id];
      const msg = new cls();
      for (const f of cls.FIELDS) msg[f.name] = randomValue(f, rnd);
      let buf = (signed ? signer : plain).serialize(msg, seq++ & 255);
      if (signed) buf = signer.sign(buf, 9, key, t0 + seq);
      datagrams.push(buf);
      expected.push({ msgid: id, signed, fields: expectedFields(cls, msg) });
    }
  }
  // The bad ones, each in its own datagram, between good frames.
  const good = datagrams[0];
  const badCrc = Buffer.from(good);
  badCrc[10] ^= 0x5a;
  const truncated = good.subarray(0, good.length - 3);
  const malformed = Buffer.from(good);
  malformed[2] = 0x80;  // an incompatibility flag nobody defines
  const unknown = plain.serialize(new L.common.ParamValue(), 0);  // PARAM_VALUE: not a message Kestrel knows
  const all = [badCrc, ...datagrams.slice(0, 5), truncated, ...datagrams.slice(5, 10), malformed, unknown, ...datagrams.slice(10)];
  const file = Buffer.concat(all.flatMap((d) => [Buffer.from([d.length & 255, d.length >> 8]), d]));
  const bin = path.join(a.work, 'node.bin');
  fs.writeFileSync(bin, file);
  const lines = L.execFileSync(a.tool, ['decode', bin, '--key', PASS, '--datagrams']).toString().trim().split('\n').map(JSON.parse);
  const stats = lines.pop().stats;
  L.check(lines.length === expected.length, `Kestrel parsed ${lines.length} of ${expected.length} node-mavlink frames`);
  L.check(stats.bad_crc === 1 && stats.truncated === 1 && stats.malformed === 1 && stats.unknown_message === 1,
          `Kestrel's drop counts: ${JSON.stringify(stats)}`);
  L.check(stats.bad_signature === 0, `Kestrel rejected ${stats.bad_signature} node-mavlink signatures`);
  lines.forEach((got, i) => {
    const e = expected[i];
    if (!e) return;
    L.check(got.msgid === e.msgid && got.sysid === 200 && got.compid === 50, `frame ${i}: header ${JSON.stringify(got)}`);
    L.check(got.signed === e.signed, `frame ${i}: signed ${got.signed}`);
    for (const [k, v] of Object.entries(e.fields)) {
      const g = got.fields[k];
      const want = typeof v === 'string' ? v : v;
      L.check(same(g, want), `${L.REGISTRY[e.msgid].MSG_NAME}.${k}: Kestrel ${JSON.stringify(g)}, node-mavlink ${JSON.stringify(v)}`);
    }
  });
  // With another key every signed frame fails the signature check.
  const wrong = L.execFileSync(a.tool, ['decode', bin, '--key', 'not the key', '--datagrams']).toString().trim().split('\n');
  const ws = JSON.parse(wrong.pop()).stats;
  L.check(ws.bad_signature === ids.length, `with a wrong key: ${ws.bad_signature} bad signatures, expected ${ids.length}`);
}

(async () => {
  const ids = await kestrelToNode();
  L.check(ids.length === 24, `Kestrel encoded ${ids.length} message types`);
  await nodeToKestrel(ids);
  L.finish('mavlink codec interop');
})().catch((e) => {
  console.error(e);
  process.exit(1);
});
