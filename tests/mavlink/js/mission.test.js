// A node-mavlink ground station against `kestrel sim serve --mavlink 0` (a separate process, ports
// chosen free at run time): it sees the vehicle's HEARTBEAT, sends bad frames (wrong CRC, truncated,
// malformed, unknown message) and reads them counted in SYS_STATUS and a STATUSTEXT; uploads a
// waypoint mission, downloads it back, arms and starts it; the mission is flown (every item
// reached near its waypoint, landed at home, disarmed), and the positions it saw in
// GLOBAL_POSITION_INT agree with the telemetry of Kestrel's own JSON protocol at the same instants.
'use strict';
const net = require('net');
const L = require('./lib');
const { common, minimal } = L;

const a = L.args();
const HOME = { lat: 58.395, lon: 15.578 };
const M_PER_DEG_LAT = 111320;
const mPerDegLon = M_PER_DEG_LAT * Math.cos((HOME.lat * Math.PI) / 180);
const at = (north, east) => ({ lat: HOME.lat + north / M_PER_DEG_LAT, lon: HOME.lon + east / mPerDegLon });
const horiz = (p, q) => Math.hypot((p.lat - q.lat) * M_PER_DEG_LAT, (p.lon - q.lon) * mPerDegLon);

function item(seq, command, pos, alt) {
  const it = new common.MissionItemInt();
  it.targetSystem = 1, it.targetComponent = 1, it.seq = seq, it.frame = 6;  // GLOBAL_RELATIVE_ALT_INT
  it.command = command, it.current = seq === 0 ? 1 : 0, it.autocontinue = 1;
  it.x = Math.round(pos.lat * 1e7), it.y = Math.round(pos.lon * 1e7), it.z = alt;
  return it;
}

function commandLong(command, params = []) {
  const c = new common.CommandLong();
  c.targetSystem = 1, c.targetComponent = 1, c.command = command, c.confirmation = 0;
  for (let i = 0; i < 7; i++) c[`_param${i + 1}`] = params[i] || 0;
  return c;
}

function jsonTelemetry(port, token, samples) {
  const sock = net.connect(port, '127.0.0.1');
  let buf = '';
  sock.on('data', (d) => {
    buf += d;
    let nl;
    while ((nl = buf.indexOf('\n')) >= 0) {
      const line = JSON.parse(buf.slice(0, nl));
      buf = buf.slice(nl + 1);
      if (line.ok) sock.write('{"cmd":"subscribe","rate_hz":10}\n');
      if (line.type === 'telemetry') samples.push(line);
    }
  });
  sock.write(JSON.stringify({ auth: token }) + '\n');
  return sock;
}

(async () => {
  const sim = await L.startSim(a.kestrel, ['--mavlink', '0', '--speed', '10']);
  const gcs = new L.Station(sim.ready.mavlink);
  const beat = setInterval(() => {
    const hb = new minimal.Heartbeat();
    hb.type = 6, hb.autopilot = 8, hb.mavlinkVersion = 3;
    gcs.send(hb);
  }, 300);
  const json = [];
  const tcp = jsonTelemetry(sim.ready.port, sim.ready.token, json);
  const positions = [];
  gcs.on('GLOBAL_POSITION_INT', (m) => positions.push({ t_ms: m.timeBootMs, lat: m.lat / 1e7, lon: m.lon / 1e7, alt: m.relativeAlt / 1000 }));
  const texts = [];
  gcs.on('STATUSTEXT', (m) => texts.push(m.text.replace(/\0+$/, '')));
  const reached = new Map();
  gcs.on('MISSION_ITEM_REACHED', (m) => { if (!reached.has(m.seq)) reached.set(m.seq, positions[positions.length - 1]); });
  try {
    const hb = await gcs.wait('HEARTBEAT', (_m, p) => true);
    L.check(hb.type === 4 && hb.autopilot === 0, `HEARTBEAT type ${hb.type} autopilot ${hb.autopilot}`);
    L.check((hb.baseMode & 128) === 0, 'the vehicle starts disarmed');

    // Bad frames, three of each kind, one per datagram.
    const good = gcs.protocol.serialize(commandLong(9999), 0);
    for (let i = 0; i < 3; i++) {
      const badCrc = Buffer.from(good); badCrc[12] ^= 0x33; gcs.raw(badCrc);
      gcs.raw(good.subarray(0, good.length - 4));
      const malformed = Buffer.from(good); malformed[2] = 0x40; gcs.raw(malformed);
      gcs.raw(gcs.protocol.serialize(new common.ParamValue(), 0));
    }
    const ss = await gcs.wait('SYS_STATUS', (m) => m.errorsComm >= 12);
    L.check(ss.errorsCount1 === 3 && ss.errorsCount2 === 3 && ss.errorsCount3 === 3 && ss.errorsCount4 === 3 && ss.errorsComm === 12,
            `SYS_STATUS counters: comm ${ss.errorsComm} crc ${ss.errorsCount1} trunc ${ss.errorsCount2} malformed ${ss.errorsCount3} unknown ${ss.errorsCount4}`);
    await gcs.wait('STATUSTEXT', (m) => m.text.startsWith('mavlink dropped 12'));

    // Commands before arming: an unknown one is unsupported, a take-off is denied.
    gcs.send(commandLong(9999));
    L.check((await gcs.wait('COMMAND_ACK', (m) => m.command === 9999)).result === 3, 'unknown command: MAV_RESULT_UNSUPPORTED');
    gcs.send(commandLong(22, [0, 0, 0, 0, 0, 0, 10]));
    L.check((await gcs.wait('COMMAND_ACK', (m) => m.command === 22)).result === 2, 'take-off while disarmed: MAV_RESULT_DENIED');

    // Upload.
    const wps = [at(0, 0), at(40, 0), at(40, 40), at(0, 40), at(0, 0)];
    const items = [item(0, 22, wps[0], 15), item(1, 16, wps[1], 15), item(2, 16, wps[2], 18), item(3, 16, wps[3], 15), item(4, 20, wps[4], 0)];
    const onRequest = (m) => { if (m.seq < items.length) gcs.send(items[m.seq]); };
    gcs.on('MISSION_REQUEST_INT', onRequest);
    const count = new common.MissionCount();
    count.targetSystem = 1, count.targetComponent = 1, count.count = items.length, count.missionType = 0;
    gcs.send(count);
    const ack = await gcs.wait('MISSION_ACK');
    gcs.removeListener('MISSION_REQUEST_INT', onRequest);
    L.check(ack.type === 0, `upload: MISSION_ACK ${ack.type}`);

    // Download and compare.
    const list = new common.MissionRequestList();
    list.targetSystem = 1, list.targetComponent = 1, list.missionType = 0;
    gcs.send(list);
    const c = await gcs.wait('MISSION_COUNT');
    L.check(c.count === items.length, `download: MISSION_COUNT ${c.count}`);
    for (let s = 0; s < c.count; s++) {
      const r = new common.MissionRequestInt();
      r.targetSystem = 1, r.targetComponent = 1, r.seq = s, r.missionType = 0;
      gcs.send(r);
      const got = await gcs.wait('MISSION_ITEM_INT', (m) => m.seq === s);
      const want = items[s];
      L.check(got.command === want.command && got.x === want.x && got.y === want.y && got.z === want.z && got.frame === want.frame,
              `download item ${s}: ${JSON.stringify({ c: got.command, x: got.x, y: got.y, z: got.z })}`);
    }

    // Arm, take off, fly a guided position target, then the mission from there.
    gcs.send(commandLong(400, [1]));
    L.check((await gcs.wait('COMMAND_ACK', (m) => m.command === 400)).result === 0, 'arm accepted');
    await gcs.wait('HEARTBEAT', (m) => (m.baseMode & 128) !== 0);
    gcs.send(commandLong(22, [0, 0, 0, NaN, NaN, NaN, 10]));
    L.check((await gcs.wait('COMMAND_ACK', (m) => m.command === 22)).result === 0, 'take-off accepted');
    await gcs.wait('GLOBAL_POSITION_INT', (m) => m.relativeAlt > 9500, 30000);
    const setMode = new common.SetMode();
    setMode.targetSystem = 1, setMode.baseMode = 1, setMode.customMode = 3;  // Kestrel's guided
    const goal = at(20, -10);
    const target = () => {
      const t = new common.SetPositionTargetGlobalInt();
      t.targetSystem = 1, t.targetComponent = 1, t.coordinateFrame = 6;  // GLOBAL_RELATIVE_ALT_INT
      t.typeMask = 0x38 | 0x1c0 | 0x400 | 0x800;  // position only
      t.latInt = Math.round(goal.lat * 1e7), t.lonInt = Math.round(goal.lon * 1e7), t.alt = 12;
      gcs.send(t);
    };
    target();
    gcs.send(setMode);
    L.check((await gcs.wait('COMMAND_ACK', (m) => m.command === 11)).result === 0, 'SET_MODE guided accepted');
    const stream = setInterval(target, 50);
    try {
      const echo = await gcs.wait('POSITION_TARGET_GLOBAL_INT');
      L.check(Math.abs(echo.latInt - Math.round(goal.lat * 1e7)) <= 1, 'POSITION_TARGET_GLOBAL_INT echoes the target');
      await gcs.wait('GLOBAL_POSITION_INT', (m) => horiz({ lat: m.lat / 1e7, lon: m.lon / 1e7 }, goal) < 0.5 &&
                                                   Math.abs(m.relativeAlt / 1000 - 12) < 0.5, 30000);
      await gcs.wait('HEARTBEAT', (m) => m.customMode === 3 && (m.baseMode & 8) !== 0);
    } finally {
      clearInterval(stream);
    }
    gcs.send(commandLong(300));
    L.check((await gcs.wait('COMMAND_ACK', (m) => m.command === 300)).result === 0, 'mission start accepted');
    await gcs.wait('HEARTBEAT', (m) => m.customMode === 2 && (m.baseMode & 4) !== 0, 5000);
    await gcs.wait('EXTENDED_SYS_STATE', (m) => m.landedState === 2, 30000);
    await gcs.wait('MISSION_ITEM_REACHED', (m) => m.seq === 4, 60000);
    await gcs.wait('HEARTBEAT', (m) => (m.baseMode & 128) === 0, 30000);  // landed and disarmed

    for (let s = 1; s <= 3; s++) {
      const p = reached.get(s);
      L.check(p && horiz(p, wps[s]) < 4, `item ${s} reached ${p ? horiz(p, wps[s]).toFixed(2) : '?'} m from its waypoint`);
    }
    L.check([0, 1, 2, 3, 4].every((s) => reached.has(s)), `items reached: ${[...reached.keys()]}`);
    const last = positions[positions.length - 1];
    L.check(horiz(last, wps[0]) < 1.0 && last.alt < 0.3, `landed ${horiz(last, wps[0]).toFixed(2)} m from home at ${last.alt} m`);
    const peak = Math.max(...positions.map((p) => p.alt));
    L.check(peak > 17 && peak < 19.5, `highest point ${peak} m (the mission's 18 m waypoint)`);
    L.check(texts.includes('mission complete'), `STATUSTEXT: ${texts.join(' | ')}`);

    // The same instants in both protocols: the same position.
    const byTime = new Map(positions.map((p) => [p.t_ms, p]));
    let compared = 0, worst = 0;
    for (const s of json) {
      const p = byTime.get(Math.round(s.t * 1000));
      if (!p) continue;
      compared++;
      worst = Math.max(worst, horiz(p, { lat: s.lat, lon: s.lon }), Math.abs(p.alt - s.alt_m));
    }
    L.check(compared > 100, `only ${compared} instants in both telemetry streams`);
    L.check(worst < 0.05, `MAVLink and JSON telemetry differ by up to ${worst.toFixed(3)} m`);
    console.log(`flown: ${positions.length} positions, ${compared} compared with the JSON telemetry (worst ${worst.toFixed(3)} m), landed ${horiz(last, wps[0]).toFixed(2)} m from home`);
  } finally {
    clearInterval(beat);
    tcp.destroy();
    gcs.close();
    sim.proc.kill('SIGTERM');
  }
  L.finish('mavlink mission');
})().catch((e) => {
  console.error(e);
  process.exit(1);
});
