// The ground station on the MQTT fleet bus, in a real browser (headless Chromium, puppeteer-core):
//   node station_fleet_browser_test.mjs KESTREL_BINARY SCREENSHOT_DIR WORK_DIR BROKER TRAFFIC_DATA_DIR
// BROKER (HOST:PORT) is a mosquitto the caller started (station_fleet_browser_test.py, with
// tests/fleet/fleet_harness.py). TRAFFIC_DATA_DIR is tests/traffic/data: its overtake fixture
// (road.geojson, overtake_tracks.csv: an overtake and a speeding) is moved into the default search
// area, and one track gets an id of HTML.
// 1. `kestrel station --mqtt BROKER` (the moved road as its base map) and its page; `kestrel mission run --mqtt` (two UAVs, fleet sar)
//    flies meanwhile: the page shows both bus vehicles online while they fly, their trails, chart
//    states and bodies, then offline.
// 2. `kestrel traffic --mqtt` (fleet city) on the fixture: its events appear as markers on the map and
//    rows in the event list (type, cars and tracks, time, place); the HTML track id renders as text.
// 3. The station's own flight starts (Fly): the bus vehicles, bodies and events stay beside it.
// 4. A viewer that comes later sees the same; a station started later shows the three vehicles at once
//    from the broker's retained state. Screenshot: station_fleet.png.
import fs from 'node:fs';
import path from 'node:path';
import { check, failures, killChildren, launch, run, startStation, waitFor } from './browser_common.mjs';

const [kestrel, shotDir, workDir, broker, trafficData] = process.argv.slice(2);
if (!kestrel || !shotDir || !workDir || !broker || !trafficData) {
  console.error('usage: node station_fleet_browser_test.mjs KESTREL_BINARY SCREENSHOT_DIR WORK_DIR BROKER TRAFFIC_DATA_DIR');
  process.exit(2);
}
const TOKEN = 'fleet-browser-token';
const HOSTILE = '<img src=x onerror="window.__pwned=1">';
// From the fixture's road (around 58.4108, 15.6260) into the station's default area (58.4000-58.4014, 15.5200-15.5241).
const DLAT = -0.0101, DLON = -0.1040;

function movedFixture(dir) {
  fs.mkdirSync(dir, { recursive: true });
  const roads = JSON.parse(fs.readFileSync(path.join(trafficData, 'road.geojson'), 'utf8'));
  const move = (c) => (typeof c[0] === 'number' ? [c[0] + DLON, c[1] + DLAT, ...c.slice(2)] : c.map(move));
  for (const f of roads.features) if (f.geometry && f.geometry.coordinates) f.geometry.coordinates = move(f.geometry.coordinates);
  fs.writeFileSync(path.join(dir, 'road.geojson'), JSON.stringify(roads));
  const lines = fs.readFileSync(path.join(trafficData, 'overtake_tracks.csv'), 'utf8').trim().split('\n');
  const head = lines[0].split(',');
  const [it, ilat, ilon] = ['track_id', 'lat', 'lon'].map((n) => head.indexOf(n));
  const out = [lines[0]];
  for (const l of lines.slice(1)) {
    const f = l.split(',');
    if (f[it] === '3') f[it] = HOSTILE;  // the overtaker's second track: its id is HTML
    f[ilat] = (Number(f[ilat]) + DLAT).toFixed(7);
    f[ilon] = (Number(f[ilon]) + DLON).toFixed(7);
    out.push(f.join(','));
  }
  fs.writeFileSync(path.join(dir, 'tracks.csv'), out.join('\n') + '\n');
  return { roads: path.join(dir, 'road.geojson'), tracks: path.join(dir, 'tracks.csv') };
}

// What the page shows of the bus.
const busView = () => {
  const rows = [...document.querySelectorAll('#bus-uavs tbody tr')].map((r) => [...r.cells].map((c) => c.textContent));
  const events = [...document.querySelectorAll('#events li.bus')].map((l) => l.textContent);
  return {
    rows, events, fleet: window.kestrelStats.fleet, bodies: window.kestrelStats.bodies,
    traffic: events.filter((t) => /overtake|speeding/.test(t)),
    trails: [...document.querySelectorAll('path')].length,
    injected: document.querySelectorAll('#panel img, #panel script, .leaflet-tooltip img').length,
    pwned: window.__pwned,
  };
};

const browser = await launch();
const result = {};
try {
  const fixture = movedFixture(path.join(workDir, 'fixture'));
  const st = await startStation(kestrel, ['--token', TOKEN, '--speed', '0', '--mqtt', broker, '--roads', fixture.roads]);
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('dialog', (d) => { errors.push('dialog ' + d.message()); d.dismiss(); });
  page.on('request', (r) => { if (!r.url().startsWith(st.base) && !r.url().startsWith('ws://')) errors.push('off-site request ' + r.url()); });
  await page.goto(st.base + '?token=' + TOKEN, { waitUntil: 'load' });
  await waitFor(page, () => window.kestrelStats.fleet && window.kestrelStats.fleet.connected === true, 10000, 'the station on the bus');
  check(await page.evaluate(() => !document.getElementById('bus').hidden), 'the fleet bus section shows');

  // ---- 1: two vehicles fly on the bus ----
  const mission = run(kestrel, ['mission', 'run', '--mqtt', broker, '--fleet', 'sar', '--name', 'bus',
                                '--out', path.join(workDir, 'mission')]);
  const sawLive = await waitFor(page, () => {
    const rows = [...document.querySelectorAll('#bus-uavs tbody tr')].map((r) => [...r.cells].map((c) => c.textContent));
    return rows.length === 2 && rows.every((r) => r[1] === 'online' && r[2] !== '' && r[3] !== '–');
  }, 20000, 'both bus vehicles online and flying');
  check(sawLive, 'both bus vehicles seen online with a chart state and a height while they fly');
  const m = await mission;
  check(m.code === 0, 'kestrel mission run --mqtt: exit ' + m.code);
  await waitFor(page, () => [...document.querySelectorAll('#bus-uavs tbody tr')].every((r) => r.cells[1].textContent === 'offline'),
                10000, 'both bus vehicles offline after the run');
  const after = await page.evaluate(busView);
  check(after.rows.every((r) => r[2] === 'landed'), 'their chart state is landed: ' + after.rows.map((r) => r[2]).join(', '));
  const bodies = after.rows.reduce((n, r) => n + Number(r[5]), 0);
  check(bodies >= 8 && after.bodies === bodies, `bodies confirmed on the bus, on the map: ${bodies} / ${after.bodies}`);
  const trailPoints = await page.evaluate(() => window.kestrel.busTrailPoints());
  check(trailPoints.length === 2 && trailPoints.every((n) => n > 50), 'two trails on the map: ' + trailPoints.join(', '));

  // ---- 2: traffic events ----
  const tr = await run(kestrel, ['traffic', '--roads', fixture.roads, '--tracks', fixture.tracks, '--mqtt', broker, '--fleet', 'city']);
  check(tr.code === 0, 'kestrel traffic --mqtt: exit ' + tr.code + (tr.code ? ' ' + tr.err : ''));
  await waitFor(page, () => window.kestrelStats.fleet.traffic_markers === 2 &&  // events at once, the row with the next "fleet" message
                [...document.querySelectorAll('#bus-uavs tbody tr')].some((r) => r.cells[6].textContent === '2'),
                10000, 'two traffic markers, the traffic row');
  const v = await page.evaluate(busView);
  result.traffic_rows = v.traffic;
  check(v.rows.length === 3 && v.rows.some((r) => r[0] === 'city/traffic' && r[6] === '2'), 'the traffic reasoning listed with 2 events');
  const ov = v.traffic.find((t) => t.includes('overtake')) || '';
  check(/overtake 8\.\d–9\.\d s: overtaken: car 1 \(track 1\); overtaker: car 2 \(tracks 2, <img src=x onerror="window.__pwned=1">\); road: main at 58\.40\d+, 15\.52\d+ \[city\/traffic\]/.test(ov),
        'the overtake row: type, cars and tracks, time, place: ' + ov);
  check(v.traffic.some((t) => t.includes('speeding')), 'the speeding row');
  const tips = await page.evaluate(() => window.kestrel.trafficMarkers());
  check(tips.length === 2 && tips.every((t) => t.lat > 58.4 && t.lat < 58.4014 && t.lon > 15.52 && t.lon < 15.5241),
        'the markers where the events happened: ' + JSON.stringify(tips.map((t) => [t.lat.toFixed(5), t.lon.toFixed(5)])));
  check(tips.some((t) => t.text.includes(HOSTILE)), 'a marker\'s tooltip shows the HTML track id as text');
  check(v.injected === 0 && v.pwned === undefined, 'no injected element, no script ran');

  // ---- 3: the station's own flight beside the bus ----
  await page.click('#draw');
  const corners = [[58.40005, 15.52005], [58.40005, 15.52407], [58.40139, 15.52407], [58.40139, 15.52005]];
  const px = await page.evaluate((cs) => {
    const mp = window.kestrel.map, r = mp.getContainer().getBoundingClientRect();
    mp.fitBounds(L.latLngBounds(cs).pad(0.3), { animate: false });
    return cs.map((c) => { const p = mp.latLngToContainerPoint(c); return [p.x + r.left, p.y + r.top]; });
  }, corners);
  for (const [x, y] of px) await page.mouse.click(x, y);
  await page.click('#finish');
  await waitFor(page, () => document.querySelectorAll('#plan tbody tr').length === 2, 10000, 'the plan');
  await waitFor(page, () => !document.getElementById('fly').disabled, 5000, 'Fly enabled');
  await page.click('#fly');
  await waitFor(page, () => window.kestrelStats.run === 1 && window.kestrelStats.telemetry > 20, 30000, 'the station\'s own flight');
  const beside = await page.evaluate(busView);
  check(beside.rows.length === 3 && beside.traffic.length === 2 && beside.fleet.traffic_markers === 2,
        'the bus vehicles, traffic rows and markers stay while the station flies its own: ' + beside.rows.length + ' / ' + beside.traffic.length);
  check(await page.evaluate(() => document.querySelectorAll('#uavs tbody tr').length) === 2, 'its own two UAVs beside them');
  await page.evaluate(() => window.kestrel.fleet.fit());
  await new Promise((r) => setTimeout(r, 500));
  fs.mkdirSync(shotDir, { recursive: true });
  await page.screenshot({ path: path.join(shotDir, 'station_fleet.png') });

  // ---- 4: later viewers and a later station ----
  const late = await browser.newPage();
  await late.goto(st.base, { waitUntil: 'load' });
  await waitFor(late, () => window.kestrelStats.fleet && window.kestrelStats.fleet.traffic_markers === 2, 10000, 'a later viewer\'s snapshot');
  const lv = await late.evaluate(busView);
  check(lv.rows.length === 3 && lv.traffic.length === 2, 'a later viewer sees the three vehicles and both events');
  check((await late.evaluate(() => window.kestrel.busTrailPoints())).filter((n) => n > 50).length === 2, 'and the trails');
  const st2 = await startStation(kestrel, ['--mqtt', broker, '--fleet', 'sar']);
  const p2 = await browser.newPage();
  await p2.goto(st2.base, { waitUntil: 'load' });
  await waitFor(p2, () => document.querySelectorAll('#bus-uavs tbody tr').length === 2, 10000, 'a later station: the retained vehicles');
  const rv = await p2.evaluate(busView);
  check(rv.rows.length === 2 && rv.rows.every((r) => r[1] === 'offline' && r[2] === 'landed'),
        'a station started later shows fleet sar\'s two vehicles at once, offline and landed: ' + JSON.stringify(rv.rows));
  check(errors.length === 0, 'no page errors, nothing fetched off-site: ' + errors.join('; '));
  st.proc.kill('SIGTERM');
  st2.proc.kill('SIGTERM');
} catch (e) {
  check(false, 'exception: ' + (e && e.stack ? e.stack : e));
} finally {
  await browser.close();
  killChildren();
}
console.log(JSON.stringify(result));
console.log(failures() === 0 ? 'station fleet browser test: all passed' : `station fleet browser test: ${failures()} failed`);
process.exit(failures() === 0 ? 0 : 1);
