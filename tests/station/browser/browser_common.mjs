// What the station's browser scenarios share: checks that count failures, `kestrel station` (and
// other kestrel commands) as children killed at the end, waiting in the page, and headless Chromium
// (Debian's, driven by puppeteer-core).
import { spawn } from 'node:child_process';
import puppeteer from 'puppeteer-core';

export const children = [];
let failed = 0;
export function check(ok, what) {
  console.log((ok ? 'ok    ' : 'FAIL  ') + what);
  if (!ok) failed++;
  return ok;
}
export const failures = () => failed;

/// `kestrel station --port 0 ARGS...`; resolves with {base, token, proc} once it prints its address.
export function startStation(kestrel, args) {
  return new Promise((resolve, reject) => {
    const p = spawn(kestrel, ['station', '--port', '0', ...args], { stdio: ['ignore', 'pipe', 'inherit'] });
    children.push(p);
    let out = '';
    const timer = setTimeout(() => reject(new Error('station did not start: ' + out)), 15000);
    p.stdout.on('data', (d) => {
      out += d;
      const m = out.match(/listening on (http:\/\/127\.0\.0\.1:(\d+)\/)\?token=(\S+)/);
      if (m) { clearTimeout(timer); resolve({ base: m[1], token: m[3], proc: p }); }
    });
    p.on('exit', (code) => reject(new Error('station exited ' + code + ': ' + out)));
  });
}

/// `kestrel ARGS...`; resolves with its exit status and stderr once it ends.
export function run(kestrel, args) {
  return new Promise((resolve) => {
    const p = spawn(kestrel, args, { stdio: ['ignore', 'ignore', 'pipe'] });
    children.push(p);
    let err = '';
    p.stderr.on('data', (d) => { err += d; });
    p.on('exit', (code) => resolve({ code, err }));
  });
}

export async function waitFor(page, fn, timeout, what, ...args) {
  try {
    await page.waitForFunction(fn, { timeout, polling: 50 }, ...args);
    return true;
  } catch (e) {
    check(false, 'timed out waiting for ' + what);
    return false;
  }
}

export function launch() {
  return puppeteer.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    // Every viewer runs at full speed even when not the front tab (no timer or renderer throttling).
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--no-first-run', '--window-size=1400,900',
           '--disable-background-timer-throttling', '--disable-renderer-backgrounding', '--disable-backgrounding-occluded-windows'],
    defaultViewport: { width: 1400, height: 900 },
  });
}

export function killChildren() {
  for (const c of children) if (c.exitCode === null) c.kill('SIGTERM');
}
