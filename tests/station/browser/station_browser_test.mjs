// The ground station in a real browser: headless Chromium (Debian's) driven by puppeteer-core.
//   node station_browser_test.mjs KESTREL_BINARY SCREENSHOT_DIR WORK_DIR
// 1. `kestrel station` on a free port; the page loads (ready <= 1 s after navigation start).
// 2. An area is drawn by mouse clicks on the map, its plan appears for both UAVs, Fly is pressed: two
//    simulated UAVs fly it; trails, footprints, coverage, bodies and events appear; a second viewer
//    without the token watches the same flight and cannot fly. Telemetry latency (the producing
//    step's wall time in the station to the page having drawn it) p99 <= 100 ms.
// 3. A run folder whose chart state, body class and file names are HTML is replayed with the time
//    slider: all of it renders as text, no script runs.
// Prints one JSON line of measurements; exits non-zero on any failure. Screenshots: station_*.png.
import fs from 'node:fs';
import path from 'node:path';
import { check, failures, launch, killChildren, startStation as start, waitFor } from './browser_common.mjs';

const [kestrel, shotDir, workDir] = process.argv.slice(2);
if (!kestrel || !shotDir || !workDir) {
  console.error('usage: node station_browser_test.mjs KESTREL_BINARY SCREENSHOT_DIR WORK_DIR');
  process.exit(2);
}
const TOKEN = 'browser-test-token';
const startStation = (args) => start(kestrel, args);

// A run folder whose strings are markup: it must be shown as text.
function hostileRun(dir) {
  fs.rmSync(dir, { recursive: true, force: true });
  fs.mkdirSync(dir, { recursive: true });
  fs.writeFileSync(path.join(dir, 'summary.json'), JSON.stringify({
    complete: true, area: { polygon: [[58.4, 15.52], [58.4, 15.52412], [58.40144, 15.52412], [58.40144, 15.52]] },
  }));
  const header = 't,utc,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground\n';
  let csv = header;
  for (let i = 0; i <= 100; ++i)
    csv += `${(i * 0.5).toFixed(2)},u,${(58.4 + i * 0.00001).toFixed(8)},15.521,${Math.min(20, i)},0,0,0,0,` +
           `${i < 50 ? 'scan' : '<img src=x onerror="window.__pwned=1"><script>window.__pwned=2</script>'},0\n`;
  fs.writeFileSync(path.join(dir, 'telemetry_uav0.csv'), csv);
  fs.writeFileSync(path.join(dir, 'events.jsonl'), JSON.stringify({
    uav: 0, certainty: 0.97, class: '<script>window.__pwned=3</script>', event: 'body_confirmed', id: 7,
    lat: 58.4007, lon: 15.5222, t: 10,
  }) + '\n');
}

const browser = await launch();
const result = {};
try {
  // ---- 1-2: live ----
  const live = await startStation(['--token', TOKEN, '--speed', '20']);
  const page = await browser.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('requestfailed', (r) => { if (!r.url().startsWith(live.base)) errors.push('external request ' + r.url()); });
  page.on('request', (r) => { if (!r.url().startsWith(live.base) && !r.url().startsWith('ws://') && !r.url().startsWith('data:')) errors.push('off-site request ' + r.url()); });
  await page.goto(live.base + '?token=' + TOKEN, { waitUntil: 'load' });
  await waitFor(page, () => window.kestrelStats && window.kestrelStats.ready_ms !== null, 5000, 'page ready');
  result.ready_first_ms = await page.evaluate(() => window.kestrelStats.ready_ms);  // a new renderer process included
  await page.reload({ waitUntil: 'load' });
  await waitFor(page, () => window.kestrelStats && window.kestrelStats.ready_ms !== null, 5000, 'page ready again');
  result.ready_ms = await page.evaluate(() => window.kestrelStats.ready_ms);
  // Timings are measured and printed, never asserted (the project's rule: no timed tests; the
  // figures go to docs/PERFORMANCE.md).
  console.log(`info  page ready in ${result.ready_first_ms.toFixed(0)} ms first, ${result.ready_ms.toFixed(0)} ms reloaded`);

  // Draw the area: click its corners on the map (the default area's, a little inside).
  await page.waitForFunction(() => window.kestrel.map.getZoom() > 15, { timeout: 5000 });
  const corners = [[58.40005, 15.52005], [58.40005, 15.52407], [58.40139, 15.52407], [58.40139, 15.52005]];
  const px = await page.evaluate((cs) => {
    const m = window.kestrel.map, r = m.getContainer().getBoundingClientRect();
    return cs.map((c) => { const p = m.latLngToContainerPoint(c); return [p.x + r.left, p.y + r.top]; });
  }, corners);
  await page.click('#draw');
  for (const [x, y] of px) await page.mouse.click(x, y);
  await page.click('#finish');
  await waitFor(page, () => document.querySelectorAll('#plan tbody tr').length === 2, 10000, 'the plan of two UAVs');
  const plannedArea = await page.evaluate(() => document.getElementById('message').textContent);
  check(/planned: 2 UAVs/.test(plannedArea), 'plan shown: ' + plannedArea);

  // A second viewer, without the token: watches only.
  const viewer = await browser.newPage();
  await viewer.goto(live.base, { waitUntil: 'load' });
  await waitFor(viewer, () => window.kestrelStats && window.kestrelStats.ready_ms !== null, 5000, 'second viewer ready');
  check(await viewer.evaluate(() => document.getElementById('fly').disabled), 'Fly disabled without the token');

  await page.bringToFront();
  await waitFor(page, () => !document.getElementById('fly').disabled, 5000, 'Fly enabled');
  await page.click('#fly');
  await waitFor(page, () => window.kestrelStats.bodies >= 4, 60000, 'bodies confirmed');
  fs.mkdirSync(shotDir, { recursive: true });
  await page.screenshot({ path: path.join(shotDir, 'station_live.png') });
  await waitFor(page, () => window.kestrelStats.finished !== null, 120000, 'the flight to end');
  const s = await page.evaluate(() => {
    const st = window.kestrelStats, m = window.kestrel.map;
    let trail = 0, coverage = 0;
    m.eachLayer((l) => { if (l instanceof L.Polyline && !(l instanceof L.Polygon) && l.getLatLngs().length > 50) trail++; });
    m.eachLayer((l) => { if (l instanceof L.Polygon && l.options.stroke === false) coverage++; });
    return {
      telemetry: st.telemetry, bodies: st.bodies, events: document.querySelectorAll('#events li').length,
      p99: st.p99(), p50: [...st.latencies].sort((a, b) => a - b)[Math.floor(st.latencies.length / 2)],
      arrival_p99: st.p99('arrivals'), n: st.latencies.length, max: Math.max(...st.latencies), finished: st.finished, trails: trail,
      coverage_polys: coverage, coverage_pct: Number(document.getElementById('coverage').textContent),
      states: [...document.querySelectorAll('#uavs td.state')].map((e) => e.textContent),
    };
  });
  await page.screenshot({ path: path.join(shotDir, 'station_done.png') });
  result.telemetry_messages = s.n;
  result.latency_p99_ms = s.p99;
  result.latency_max_ms = s.max;
  result.latency_p50_ms = s.p50;
  result.arrival_p99_ms = s.arrival_p99;
  check(s.telemetry > 50, `telemetry messages drawn: ${s.telemetry}`);
  check(s.trails >= 2, `trails on the map: ${s.trails}`);
  check(s.coverage_polys > 20 && s.coverage_pct > 90, `coverage grew: ${s.coverage_polys} footprints, ${s.coverage_pct} %`);
  check(s.bodies >= 10, `bodies on the map: ${s.bodies}`);
  check(s.events >= 12, `events listed: ${s.events}`);
  check(s.finished && s.finished.all_landed === true, 'run finished, all landed: ' + JSON.stringify(s.finished));
  check(s.states.length === 2, 'two vehicles listed: ' + s.states.join(', '));
  check(s.p99 !== null, 'telemetry latency measured');
  console.log(`info  telemetry latency p99 ${s.p99 && s.p99.toFixed(1)} ms (p50 ${s.p50.toFixed(1)}, arrival p99 ${s.arrival_p99.toFixed(1)}), max ${s.max.toFixed(1)} ms over ${s.n} messages`);
  const vb = await viewer.evaluate(() => window.kestrelStats.bodies);
  check(vb === s.bodies, `the watcher saw the same bodies: ${vb}`);
  check(errors.length === 0, 'no page errors, nothing fetched off-site: ' + errors.join('; '));
  live.proc.kill('SIGTERM');

  // ---- 3: replay of a hostile run folder ----
  const runDir = path.join(workDir, 'hostile_run');
  hostileRun(runDir);
  const rep = await startStation(['--token', TOKEN, '--run', runDir]);
  const rp = await browser.newPage();
  rp.on('dialog', (d) => { errors.push('dialog ' + d.message()); d.dismiss(); });
  await rp.goto(rep.base + '?token=' + TOKEN, { waitUntil: 'load' });
  await waitFor(rp, () => !document.getElementById('replay').hidden && document.querySelectorAll('#uavs td.state').length === 1,
                5000, 'the replay');
  const shown = await rp.evaluate(() => ({
    state: document.querySelector('#uavs td.state').textContent,
    event: document.querySelector('#events li').textContent,
    pwned: window.__pwned, imgs: document.querySelectorAll('#panel img, #panel script').length,
  }));
  check(shown.state.startsWith('<img src=x'), 'a chart state of HTML shows as text: ' + shown.state.slice(0, 40));
  check(shown.event.includes('<script>'), 'a body class of HTML shows as text');
  check(shown.pwned === undefined && shown.imgs === 0, 'no injected element, no script ran');
  await rp.evaluate(() => { const s = document.getElementById('slider'); s.value = '12'; s.dispatchEvent(new Event('input')); });
  const at = await rp.evaluate(() => ({ clock: document.getElementById('clock').textContent,
                                        state: document.querySelector('#uavs td.state').textContent,
                                        events: document.querySelectorAll('#events li').length }));
  check(at.clock === 't=12.0 s' && at.state === 'scan' && at.events === 1, 'the slider moves the replay: ' + JSON.stringify(at));
  await rp.evaluate(() => { const s = document.getElementById('slider'); s.value = '5'; s.dispatchEvent(new Event('input')); });
  check(await rp.evaluate(() => document.querySelectorAll('#events li').length) === 0, 'before the event, no event');
  check(await rp.evaluate(() => document.getElementById('fly').disabled), 'no flying while replaying');
  rep.proc.kill('SIGTERM');
} catch (e) {
  check(false, 'exception: ' + (e && e.stack ? e.stack : e));
} finally {
  await browser.close();
  killChildren();
}
result.load_average = fs.readFileSync('/proc/loadavg', 'utf8').split(' ').slice(0, 3).map(Number);
console.log(JSON.stringify(result));
console.log(failures() === 0 ? 'station browser test: all passed' : `station browser test: ${failures()} failed`);
process.exit(failures() === 0 ? 0 : 1);
