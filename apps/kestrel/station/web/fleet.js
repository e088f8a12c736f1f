// The fleet bus on the ground station's page (docs/STATION.md, "The fleet bus"): every vehicle the
// station hears on MQTT (`kestrel station --mqtt`), beside the station's own: marker, trail, a row with
// its status (online / offline / lost), chart state, height, speed, bodies and traffic events; the
// traffic events as markers on the map. Like station.js, everything goes through textContent or
// Leaflet geometry, never innerHTML: a vehicle, a chart state or an event type "<script>" is text.
'use strict';

window.KestrelFleet = function (ctx) {
  const { map, text, fixed, $, stats } = ctx;
  const COLOURS = ['#0b7d77', '#b5651d', '#6a5acd', '#7a7a00', '#b03060', '#2f4f4f'];
  const MAX_MARKERS = 1000;  // traffic markers kept on the map (the station keeps as many events)
  const layers = {
    trails: L.layerGroup().addTo(map),
    vehicles: L.layerGroup().addTo(map),
    traffic: L.layerGroup().addTo(map),
  };
  const vehicles = new Map();  // id "fleet/vehicle" -> {marker, trail, points, row, cells}
  const markers = [];
  let colour = 0;
  const fs = { vehicles: 0, traffic_markers: 0, traffic_events: 0, bus_events: 0, messages: 0, connected: null, counters: null };
  stats.fleet = fs;

  function vehicleOf(id) {
    let v = vehicles.get(id);
    if (v) return v;
    const col = COLOURS[colour++ % COLOURS.length];
    v = {
      col,
      marker: L.circleMarker([0, 0], { radius: 7, color: '#000', weight: 1.5, fillColor: col, fillOpacity: 1, dashArray: '3 2' }),
      trail: L.polyline([], { color: col, weight: 2, dashArray: '6 3' }).addTo(layers.trails),
      points: [],
      label: text('span', ''),
      row: document.createElement('tr'),
      cells: [],
    };
    v.marker.bindTooltip(v.label);
    for (let k = 0; k < 7; ++k) v.cells.push(text('td', '', k === 2 ? 'state' : ''));
    const sw = text('span', '', 'swatch');
    sw.style.background = col;
    v.cells[0].append(sw, text('span', id));
    v.row.append(...v.cells);
    v.row.onclick = () => { if (v.points.length) map.panTo(v.points[v.points.length - 1]); };
    $('bus-uavs').tBodies[0].append(v.row);
    vehicles.set(id, v);
    fs.vehicles = vehicles.size;
    return v;
  }

  function remove(id) {
    const v = vehicles.get(id);
    if (!v) return;
    layers.trails.removeLayer(v.trail);
    layers.vehicles.removeLayer(v.marker);
    v.row.remove();
    vehicles.delete(id);
    fs.vehicles = vehicles.size;
  }

  // One vehicle entry of the station (as in /api/state); `trail`: points to add, or (snapshot) all.
  function show(e, replaceTrail) {
    const v = vehicleOf(e.id);
    if (replaceTrail) v.points = (e.trail || []).slice();
    else for (const p of e.trail || []) v.points.push(p);
    if (v.points.length > 4000) v.points.splice(0, v.points.length - 4000);
    v.trail.setLatLngs(v.points);
    const state = (e.configuration && e.configuration.length ? e.configuration.join(', ') : e.mode) || '';
    if (typeof e.lat === 'number' && typeof e.lon === 'number') {
      if (!layers.vehicles.hasLayer(v.marker)) v.marker.addTo(layers.vehicles);
      v.marker.setLatLng([e.lat, e.lon]);
    }
    v.marker.setStyle({ fillOpacity: e.status === 'online' ? 1 : 0.35 });
    v.label.textContent = e.id + ' (' + e.status + '): ' + state;
    const c = v.cells;
    c[1].textContent = e.status;
    c[1].className = 'bus-' + (e.status === 'online' || e.status === 'offline' || e.status === 'lost' ? e.status : 'unknown');
    c[2].textContent = state;
    c[3].textContent = fixed(e.alt, 1);
    c[4].textContent = fixed(e.speed, 1);
    c[5].textContent = String(e.bodies || 0);
    c[6].textContent = String(e.traffic_events || 0);
  }

  // The "fleet" feed message, or a snapshot's bus entries: every vehicle the station has; any other is gone.
  function sync(list, replaceTrail) {
    const seen = new Set();
    for (const e of list) { show(e, replaceTrail); seen.add(e.id); }
    for (const id of [...vehicles.keys()]) if (!seen.has(id)) remove(id);
  }

  function trafficText(e) {
    const when = typeof e.t_start === 'number' && typeof e.t_end === 'number'
      ? fixed(e.t_start, 1) + '–' + fixed(e.t_end, 1) + ' s' : 't=' + fixed(e.t, 1) + ' s';
    const where = typeof e.lat === 'number' ? ' at ' + fixed(e.lat, 5) + ', ' + fixed(e.lon, 5) : ' (no place)';
    return String(e.traffic_type) + ' ' + when + ': ' + (e.involved || []).join('; ') + where + ' [' + e.uav + ']';
  }

  function eventText(e) {
    switch (e.kind) {
      case 'traffic': return trafficText(e);
      case 'bus_status': return e.uav + ' ' + e.status + (e.retained ? ' (retained)' : '');
      default: return null;  // the station's own wording (bodies)
    }
  }

  function marker(e) {
    if (typeof e.lat !== 'number' || typeof e.lon !== 'number') return;
    const m = L.circleMarker([e.lat, e.lon], { radius: 8, color: '#4b0082', weight: 2, fillColor: '#c77dff', fillOpacity: 0.85 });
    m.bindTooltip(text('span', trafficText(e)));
    m.addTo(layers.traffic);
    markers.push(m);
    if (markers.length > MAX_MARKERS) layers.traffic.removeLayer(markers.shift());
    fs.traffic_markers = markers.length;
  }

  function onEvent(e) {
    fs.bus_events++;
    if (e.kind === 'traffic') { fs.traffic_events++; marker(e); }
  }

  function reset() {
    for (const k of Object.keys(layers)) layers[k].clearLayers();
    vehicles.clear();
    markers.length = 0;
    $('bus-uavs').tBodies[0].replaceChildren();
    fs.vehicles = fs.traffic_markers = fs.traffic_events = fs.bus_events = 0;
  }

  function onFleet(m) {
    fs.messages++;
    fs.connected = m.connected;
    fs.counters = m.counters;
    sync(m.vehicles || [], false);
    status(m.connected, m.counters);
  }

  function status(connected, counters) {
    $('bus').hidden = false;
    $('bus-status').textContent = (connected ? 'connected' : 'not connected') +
      (counters ? ' · ' + counters.vehicles + ' vehicle(s) · ' + (counters.malformed || 0) + ' malformed' : '');
  }

  function onSnapshot(s) {
    reset();
    if (!s.fleet) return;
    fs.connected = s.fleet.connected;
    status(s.fleet.connected, s.fleet);
    sync((s.uavs || []).filter((e) => e.source === 'bus'), true);
  }  // the snapshot's bus events come through onEvent (station.js shows every event)

  // Fits the map to every bus vehicle's trail and every traffic marker.
  function fit() {
    const b = L.latLngBounds([]);
    for (const v of vehicles.values()) for (const p of v.points) b.extend(p);
    for (const m of markers) b.extend(m.getLatLng());
    if (b.isValid()) map.fitBounds(b.pad(0.15));
  }
  $('bus-fit').onclick = fit;

  // For the browser test and a curious operator: each trail's length, each traffic marker.
  const busTrailPoints = () => [...vehicles.values()].map((v) => v.points.length);
  const trafficMarkers = () => markers.map((m) => ({ lat: m.getLatLng().lat, lon: m.getLatLng().lng, text: m.getTooltip().getContent().textContent }));
  return { onFleet, onEvent, onSnapshot, eventText, fit, busTrailPoints, trafficMarkers };
};
