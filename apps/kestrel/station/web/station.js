// The Kestrel ground station's page (docs/STATION.md). Everything it shows of the station's data goes
// through textContent or Leaflet's own geometry: never innerHTML, so a chart state, an id or a file
// name such as "<script>" renders as text. No online tiles: the base map is a plain grid, or the
// project's road GeoJSON when the station was started with --roads.
'use strict';

(function () {
  const COLOURS = ['#1f6fd1', '#d1491f', '#2b9a3d', '#8a3bd1', '#c9a100', '#1fb5c9', '#d11f8f', '#555555'];
  const params = new URLSearchParams(location.search);
  const token = params.get('token') || '';
  const $ = (id) => document.getElementById(id);
  const now = () => performance.timeOrigin + performance.now();
  const text = (tag, s, cls) => {
    const e = document.createElement(tag);
    e.textContent = s === undefined || s === null ? '' : String(s);
    if (cls) e.className = cls;
    return e;
  };
  const fixed = (x, n) => (typeof x === 'number' && isFinite(x) ? x.toFixed(n) : '–');

  // What the browser test and a curious operator can read: readiness, latencies, counts.
  const stats = {
    ready_ms: null, latencies: [], arrivals: [], telemetry: 0, events: 0, bodies: 0, last_seq: 0, run: 0, finished: null,
    p99(which) {
      const v = this[which || 'latencies'];
      if (!v.length) return null;
      const s = [...v].sort((a, b) => a - b);
      return s[Math.min(s.length - 1, Math.floor(0.99 * s.length))];
    },
  };
  window.kestrelStats = stats;

  // ---- the map: no tiles, a grid drawn on canvas (and roads when given) ----
  const map = L.map('map', { preferCanvas: true, zoomControl: true, attributionControl: false, maxZoom: 22 });
  const Grid = L.GridLayer.extend({
    createTile(coords) {
      const c = document.createElement('canvas');
      const size = this.getTileSize();
      c.width = size.x, c.height = size.y;
      const g = c.getContext('2d');
      g.fillStyle = '#eef1ea';
      g.fillRect(0, 0, size.x, size.y);
      g.strokeStyle = '#d3d9cd';
      g.lineWidth = 1;
      for (let k = 0; k <= 4; ++k) {
        const p = (k * size.x) / 4 + 0.5;
        g.beginPath(); g.moveTo(p, 0); g.lineTo(p, size.y); g.stroke();
        g.beginPath(); g.moveTo(0, p); g.lineTo(size.x, p); g.stroke();
      }
      g.strokeStyle = '#b9c2b0';
      g.strokeRect(0.5, 0.5, size.x, size.y);
      return c;
    },
  });
  new Grid({ maxZoom: 22 }).addTo(map);
  L.control.scale({ imperial: false }).addTo(map);
  map.setView([58.4007, 15.5221], 17);
  window.kestrel = { map, stats };

  const layers = {
    roads: L.layerGroup().addTo(map),
    suggested: L.layerGroup().addTo(map),
    area: L.layerGroup().addTo(map),
    plan: L.layerGroup().addTo(map),
    coverage: L.layerGroup().addTo(map),
    trails: L.layerGroup().addTo(map),
    bodies: L.layerGroup().addTo(map),
    busBodies: L.layerGroup().addTo(map),  // the fleet bus's: kept when a flight of the station's starts
    uavs: L.layerGroup().addTo(map),
  };
  // The fleet bus's vehicles and traffic events (fleet.js; shown once the station reports a bus).
  const fleet = window.KestrelFleet({ map, text, fixed, $, stats });
  Object.assign(window.kestrel, { fleet, busTrailPoints: fleet.busTrailPoints, trafficMarkers: fleet.trafficMarkers });

  // ---- the operator's area: drawn by clicks, or loaded from a file ----
  let area = null;       // [[lat, lon], ...] the area to fly
  let drawing = null;    // corners while drawing
  let drawLine = null;
  const setMessage = (s) => { $('message').textContent = s || ''; };

  function showArea(a) {
    layers.area.clearLayers();
    if (a) L.polygon(a, { color: '#333', weight: 2, fill: false, dashArray: '6 4' }).addTo(layers.area);
  }
  function startDraw() {
    drawing = [];
    layers.area.clearLayers();
    drawLine = L.polyline([], { color: '#333', weight: 2 }).addTo(layers.area);
    $('draw').classList.add('active');
    $('finish').disabled = true;
    setMessage('click the map to add corners, then Finish');
  }
  function finishDraw() {
    if (!drawing || drawing.length < 3) return setMessage('an area needs at least 3 corners');
    const a = drawing;
    drawing = null;
    $('draw').classList.remove('active');
    $('finish').disabled = true;
    requestPlan({ area: a });
  }
  map.on('click', (e) => {
    if (!drawing) return;
    drawing.push([e.latlng.lat, e.latlng.lng]);
    drawLine.setLatLngs(drawing.concat([drawing[0]]));
    $('finish').disabled = drawing.length < 3;
  });
  $('draw').onclick = startDraw;
  $('finish').onclick = finishDraw;
  $('clear').onclick = () => { drawing = null; area = null; showArea(null); layers.plan.clearLayers(); updateFly(); setMessage(''); };
  $('file').onchange = (e) => {
    const f = e.target.files[0];
    if (!f) return;
    f.text().then((t) => requestPlan({ file: { name: f.name, text: t } }));
    e.target.value = '';
  };

  async function post(path, body, auth) {
    const headers = { 'Content-Type': 'application/json' };
    if (auth) headers.Authorization = 'Bearer ' + token;
    const r = await fetch(path, { method: 'POST', headers, body: JSON.stringify(body) });
    const j = await r.json().catch(() => ({ error: 'HTTP ' + r.status }));
    if (!r.ok) throw new Error(j.error || 'HTTP ' + r.status);
    return j;
  }

  // ---- the plan: each UAV's part and path ----
  function drawPlan(p) {
    layers.plan.clearLayers();
    const body = $('plan').tBodies[0];
    body.replaceChildren();
    if (!p) return;
    for (const u of p.uavs || []) {
      const col = COLOURS[u.id % COLOURS.length];
      L.polygon(u.part, { color: col, weight: 1, fillOpacity: 0.06 }).addTo(layers.plan);
      L.polyline(u.path, { color: col, weight: 1.5, dashArray: '4 4', opacity: 0.8 }).addTo(layers.plan);
      const tr = document.createElement('tr');
      const id = text('td', '');
      const sw = text('span', '', 'swatch');
      sw.style.background = col;
      id.append(sw, document.createTextNode(String(u.id)));
      tr.append(id, text('td', fixed(u.alt_m, 1)), text('td', fixed(u.spacing_m, 1)), text('td', fixed(u.speed_mps, 1)),
                text('td', (u.path || []).length));
      body.append(tr);
    }
    for (const pad of p.pads || [])
      L.circleMarker([pad.lat, pad.lon], { radius: 5, color: '#000', weight: 1, fillColor: '#ffd27f', fillOpacity: 1 })
        .bindTooltip(text('span', 'pad of UAV ' + pad.uav)).addTo(layers.plan);
  }
  async function requestPlan(req) {
    try {
      const p = await post('/api/plan', req, false);
      area = p.area;
      showArea(area);
      drawPlan(p);
      map.fitBounds(L.latLngBounds(area).pad(0.25));
      setMessage('planned: ' + (p.uavs || []).length + ' UAVs over ' + p.source);
    } catch (err) {
      setMessage('plan refused: ' + err.message);
    }
    updateFly();
  }

  // ---- fly ----
  let running = false, replaying = false;
  function updateFly() {
    $('fly').disabled = !token || !area || running || replaying;
    $('who').textContent = token ? (replaying ? 'replay' : '') : 'watching only (no token in the address)';
  }
  $('fly').onclick = async () => {
    try {
      const r = await post('/api/mission', { area }, true);
      setMessage('run ' + r.run + ' started');
    } catch (err) {
      setMessage('not flown: ' + err.message);
    }
  };

  // ---- live state ----
  const uavs = new Map();  // id -> {marker, trail, footprint, row}
  function uavOf(id) {
    let u = uavs.get(id);
    if (u) return u;
    const col = COLOURS[id % COLOURS.length];
    u = {
      marker: L.circleMarker([0, 0], { radius: 7, color: '#000', weight: 1.5, fillColor: col, fillOpacity: 1 }),
      trail: L.polyline([], { color: col, weight: 2 }).addTo(layers.trails),
      footprint: L.polygon([], { color: col, weight: 1, fillOpacity: 0.15 }).addTo(layers.uavs),
      points: [],
      label: text('span', 'UAV ' + id),
      row: document.createElement('tr'),
      cells: [],
      added: 0,
    };
    u.marker.bindTooltip(u.label, { permanent: false });
    for (let k = 0; k < 7; ++k) u.cells.push(text('td', k === 0 ? id : '', k === 1 ? 'state' : ''));
    u.row.append(...u.cells);
    $('uavs').tBodies[0].append(u.row);
    uavs.set(id, u);
    return u;
  }
  // A new flight of the station's clears what the previous one showed (`all`: the bus's too: a snapshot).
  function resetLive(all) {
    for (const k of ['coverage', 'trails', 'bodies', 'uavs']) layers[k].clearLayers();
    if (all) layers.busBodies.clearLayers();
    uavs.clear();
    pending = [];
    $('uavs').tBodies[0].replaceChildren();
    if (all) $('events').replaceChildren();
    else for (const li of [...$('events').children]) if (!li.classList.contains('bus')) li.remove();
    countBodies();
    $('coverage').textContent = '0.0';
  }
  function countBodies() {
    stats.bodies = layers.bodies.getLayers().length + layers.busBodies.getLayers().length;
    $('nbodies').textContent = String(stats.bodies);
  }
  function showUav(e, appendTrail) {
    const u = uavOf(e.id);
    const ll = [e.lat, e.lon];
    if (!layers.uavs.hasLayer(u.marker)) u.marker.addTo(layers.uavs);
    u.marker.setLatLng(ll);
    if (appendTrail) u.trail.setLatLngs(u.points);
    u.footprint.setLatLngs(e.footprint || []);
    u.label.textContent = 'UAV ' + e.id + ': ' + e.mode;
    const c = u.cells;
    c[1].textContent = e.mode;
    c[2].textContent = fixed(e.alt, 1);
    c[3].textContent = fixed(e.speed, 1);
    c[4].textContent = e.battery === null || e.battery === undefined ? '–' : fixed(e.battery, 0) + ' %';
    c[5].textContent = e.violations === undefined ? '' : String(e.violations);
    c[6].textContent = (e.failsafes || []).join(', ');
  }
  function showBody(e) {
    const id = 'body-' + e.uav + '-' + e.id;  // each UAV's map numbers its own bodies
    const group = e.source === 'bus' ? layers.busBodies : layers.bodies;
    let m = null;
    group.eachLayer((l) => { if (l.options.bodyId === id) m = l; });
    if (e.kind === 'body_withdrawn') { if (m) group.removeLayer(m); countBodies(); return; }
    if (!m) {
      m = L.circleMarker([e.lat, e.lon], { bodyId: id, radius: 6, color: '#a0291d', weight: 2, fillColor: '#ff5a3c', fillOpacity: 0.9 });
      m.bindTooltip(text('span', ''), { permanent: false });
      m.addTo(group);
    }
    m.setLatLng([e.lat, e.lon]);
    m.getTooltip().getContent().textContent =
      (e.class || 'body') + ' #' + e.id + ' certainty ' + fixed(e.certainty, 2) + ' (UAV ' + e.uav + ')';
    countBodies();
  }
  function eventText(e) {
    const who = e.uav === null || e.uav === undefined ? '' : ' UAV ' + e.uav;
    switch (e.kind) {
      case 'body_confirmed': return (e.class || 'body') + ' #' + e.id + ' confirmed, certainty ' + fixed(e.certainty, 2) + who;
      case 'body_withdrawn': return 'body #' + e.id + ' withdrawn' + who;
      case 'failsafe': return 'failsafe ' + e.name + who;
      case 'violation': return 'monitor violation ' + e.rule + who;
      case 'run_started': return 'run started (' + e.uavs + ' UAVs, ' + e.source + ')';
      case 'run_finished':
        return e.result && e.result.error ? 'run failed: ' + e.result.error
          : 'run finished: ' + (e.result ? e.result.bodies_found + ' of ' + e.result.bodies + ' bodies, all landed ' + e.result.all_landed : '');
      default: return String(e.kind);
    }
  }
  const MAX_BUS_LIST = 1000;  // rows of bus events in the list (as many as the station keeps)
  function showEvent(e) {
    const bus = e.source === 'bus';
    const li = text('li', 't=' + fixed(e.t, 1) + ' s  ' + ((bus && fleet.eventText(e)) || eventText(e)),
                    (bus ? 'bus ' : '') + String(e.kind || ''));
    $('events').prepend(li);
    if (String(e.kind).startsWith('body_')) showBody(e);
    if (bus) {
      fleet.onEvent(e);
      const rows = $('events').querySelectorAll('li.bus');
      if (rows.length > MAX_BUS_LIST) rows[rows.length - 1].remove();
    }
    stats.events++;
  }

  // Telemetry is drawn in batches: the messages that arrived since the last draw add their trail
  // points and swath footprints, the newest sets each vehicle's position, state and footprint. A
  // message's latency is from its producing step (wall_ms, the station's clock) to the end of the draw.
  let pending = [], drawTimer = null;
  function onTelemetry(m) {
    stats.arrivals.push(now() - m.wall_ms);  // in the page, before drawing
    pending.push(m);
    if (!drawTimer) drawTimer = setTimeout(drawTelemetry, 0);
  }
  function drawTelemetry() {
    drawTimer = null;
    const batch = pending;
    pending = [];
    if (!batch.length) return;
    for (const m of batch)
      for (const e of m.uavs) {
        const u = uavOf(e.id);
        for (const p of e.trail || []) u.points.push(p);
        for (const fp of e.swath || [])  // the swath seen grows on the map: a footprint per simulated second
          L.polygon(fp, { stroke: false, fillColor: COLOURS[e.id % COLOURS.length], fillOpacity: 0.12 }).addTo(layers.coverage);
      }
    const m = batch[batch.length - 1];
    for (const e of m.uavs) showUav(e, true);
    $('clock').textContent = 't=' + fixed(m.t, 1) + ' s';
    $('coverage').textContent = fixed(100 * m.coverage, 1);
    stats.telemetry += batch.length;
    stats.last_seq = m.seq;
    const t = now();
    for (const b of batch) stats.latencies.push(t - b.wall_ms);
  }

  function onSnapshot(s) {
    resetLive(true);
    fleet.onSnapshot(s);
    running = s.running;
    stats.run = s.run;
    if (s.plan) { area = s.plan.area; showArea(area); drawPlan(s.plan); }
    (s.trails || []).forEach((t, i) => { const u = uavOf(i); u.points = t.slice(); u.trail.setLatLngs(u.points); });
    for (const e of s.uavs || []) if (e.id !== undefined && e.source !== 'bus') showUav(e, false);
    for (const e of s.events || []) showEvent(e);
    if (s.roads) fetch('/api/roads').then((r) => r.json()).then((g) =>
      L.geoJSON(g, { style: { color: '#9a9a9a', weight: 2 }, interactive: false }).addTo(layers.roads));
    if (s.replay) startReplay();
    updateFly();
  }

  // ---- the live feed ----
  let socket = null;
  function connect() {
    const ws = new WebSocket((location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws' +
                             (token ? '?token=' + encodeURIComponent(token) : ''));
    socket = ws;
    ws.onmessage = (ev) => {
      let m;
      try { m = JSON.parse(ev.data); } catch (err) { return; }
      switch (m.type) {
        case 'hello':
          $('status').textContent = 'live · ' + (m.can_command ? 'may command' : 'watching') + ' · ' + m.viewers + ' viewer(s)';
          $('status').className = 'status live';
          break;
        case 'snapshot':
          onSnapshot(m);
          if (stats.ready_ms === null) stats.ready_ms = performance.now();
          break;
        case 'plan':
          resetLive(false); running = true; stats.run = m.run; stats.finished = null;
          area = m.plan.area; showArea(area); drawPlan(m.plan); updateFly();
          break;
        case 'telemetry': onTelemetry(m); break;
        case 'fleet': fleet.onFleet(m); break;
        case 'event':
          showEvent(m);
          if (m.kind === 'run_finished') { running = false; stats.finished = m.result; updateFly(); }
          break;
        case 'ack': if (!m.ok) setMessage('not flown: ' + m.error); break;
        default: break;
      }
    };
    ws.onclose = () => {
      $('status').textContent = 'disconnected; retrying…';
      $('status').className = 'status bad';
      setTimeout(connect, 1000);
    };
  }

  // ---- replay of a finished run folder (--run) ----
  let replay = null, playing = null;
  async function startReplay() {
    if (replay) return;
    replaying = true;
    updateFly();
    replay = await (await fetch('/api/replay')).json();
    $('replay').hidden = false;
    $('replay-source').textContent = replay.dir;
    const s = replay.summary || {};
    if (s.area && s.area.polygon) { area = s.area.polygon; showArea(area); map.fitBounds(L.latLngBounds(area).pad(0.25)); }
    if (replay.paths) L.geoJSON(replay.paths, { style: { color: '#777', weight: 1, dashArray: '4 4' }, interactive: false }).addTo(layers.plan);
    let end = 0;
    for (const u of replay.uavs) if (u.samples.length) end = Math.max(end, u.samples[u.samples.length - 1][0]);
    $('slider').max = String(end);
    $('slider').oninput = () => replayAt(Number($('slider').value));
    $('play').onclick = () => {
      if (playing) { clearInterval(playing); playing = null; $('play').textContent = 'Play'; return; }
      $('play').textContent = 'Pause';
      playing = setInterval(() => {
        const t = Math.min(end, Number($('slider').value) + 2);
        $('slider').value = String(t);
        replayAt(t);
        if (t >= end) $('play').onclick();
      }, 100);
    };
    replayAt(end);
    $('slider').value = String(end);
  }
  function replayAt(t) {
    layers.trails.clearLayers(); layers.uavs.clearLayers(); layers.bodies.clearLayers();
    uavs.clear();
    $('uavs').tBodies[0].replaceChildren();
    $('events').replaceChildren();
    stats.events = 0;
    for (const u of replay.uavs) {
      let lo = 0, hi = u.samples.length;  // the last sample at or before t
      while (lo < hi) { const mid = (lo + hi) >> 1; if (u.samples[mid][0] <= t) lo = mid + 1; else hi = mid; }
      if (lo === 0) continue;
      const trail = u.samples.slice(0, lo).map((s) => [s[1], s[2]]);
      const s = u.samples[lo - 1];
      const v = uavOf(u.id);
      v.points = trail;
      v.trail.setLatLngs(trail);
      showUav({ id: u.id, lat: s[1], lon: s[2], alt: s[3], yaw: s[4], mode: s[5], on_ground: s[6] }, false);
    }
    for (const e of replay.events) if (e.t <= t) showEvent(e);
    $('replay-time').textContent = fixed(t, 1) + ' s';
    $('clock').textContent = 't=' + fixed(t, 1) + ' s';
  }

  connect();  // first: the live feed is what makes the page ready
  // The default area as a suggestion, until the operator draws or loads one.
  post('/api/plan', {}, false).then((p) => {
    if (area) return;
    L.polygon(p.area, { color: '#888', weight: 1, fill: false, dashArray: '2 6' }).addTo(layers.suggested);
    if (!replaying) map.fitBounds(L.latLngBounds(p.area).pad(0.3));
  }).catch(() => {});
  updateFly();
})();
