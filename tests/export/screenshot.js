#!/usr/bin/env node
// Screenshots of the export viewer, taken once the page says it is ready:
//     node screenshot.js BROWSER DIR WIDTHxHEIGHT PAGE OUT.png [PAGE OUT.png ...]
// serves DIR over HTTP on 127.0.0.1 (module scripts, WebAssembly and fetch need a real
// origin), starts headless BROWSER (Chromium) driven over the DevTools protocol on a pipe,
// and for each PAGE (a path under DIR, with its #hash) opens a fresh tab, waits until the
// title is "ins viewer: ready" (the viewer's signal that a frame with everything loaded
// is on screen) and saves the screenshot. Exits 1 naming the page when its title says
// "ins viewer: error", when it is not ready within INS_SCREENSHOT_TIMEOUT seconds
// (default 180), or when it threw or logged an error, with those errors. Needs nothing beyond Node itself.
'use strict';

const fs = require('fs');
const http = require('http');
const os = require('os');
const path = require('path');
const { spawn } = require('child_process');

const [browser, root, size, ...shots] = process.argv.slice(2);
if (!browser || !root || !/^\d+x\d+$/.test(size || '') || shots.length === 0 || shots.length % 2) {
  console.error('usage: screenshot.js BROWSER DIR WIDTHxHEIGHT PAGE OUT.png [PAGE OUT.png ...]');
  process.exit(2);
}
const [width, height] = size.split('x').map(Number);
const timeout = 1000 * Number(process.env.INS_SCREENSHOT_TIMEOUT || 180);
const types = { '.html': 'text/html', '.js': 'text/javascript', '.json': 'application/json',
                '.wasm': 'application/wasm', '.glb': 'model/gltf-binary', '.png': 'image/png' };

const server = http.createServer((req, res) => {
  const file = path.join(root, decodeURIComponent(new URL(req.url, 'http://x').pathname));
  if (!file.startsWith(path.resolve(root))) return res.writeHead(403).end();
  fs.readFile(file, (err, data) => {
    if (err) return res.writeHead(404).end();
    res.writeHead(200, { 'Content-Type': types[path.extname(file)] || 'application/octet-stream' });
    res.end(data);
  });
});

function fail(message) {
  console.error(`screenshot.js: ${message}`);
  process.exit(1);
}

server.listen(0, '127.0.0.1', async () => {
  const port = server.address().port;
  let done = false;
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'ins-screenshot-'));
  // WebGL by SwiftShader (software), so no GPU is needed.
  const chrome = spawn(browser, ['--headless', '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader',
                                 '--enable-unsafe-swiftshader', '--remote-debugging-pipe', '--no-first-run',
                                 `--user-data-dir=${profile}`, `--window-size=${width},${height}`, 'about:blank'],
                       { stdio: ['ignore', 'ignore', 'ignore', 'pipe', 'pipe'] });
  let exited = false;
  const cleanup = () => {
    if (!exited) try { chrome.kill('SIGKILL'); } catch (e) { /* already gone */ }
    // best effort: a browser still shutting down may be writing into its profile
    try { fs.rmSync(profile, { recursive: true, force: true, maxRetries: 5 }); } catch (e) { /* left in tmp */ }
  };
  process.on('exit', cleanup);
  const gone = new Promise((resolve) => chrome.on('exit', (code) => {
    exited = true;
    if (!done) fail(`${browser} exited (${code}) before the screenshots were taken`);
    resolve();
  }));

  // The DevTools protocol on the pipe: JSON messages ended by NUL.
  const pending = new Map(), listeners = [];
  let nextId = 1, buffer = '';
  chrome.stdio[4].on('data', (chunk) => {
    buffer += chunk.toString('utf8');
    let end;
    while ((end = buffer.indexOf('\0')) >= 0) {
      const msg = JSON.parse(buffer.slice(0, end));
      buffer = buffer.slice(end + 1);
      if (msg.id && pending.has(msg.id)) {
        const { resolve, reject } = pending.get(msg.id);
        pending.delete(msg.id);
        if (msg.error) reject(new Error(msg.error.message));
        else resolve(msg.result);
      } else if (msg.method) {
        for (const l of listeners) l(msg);
      }
    }
  });
  const send = (method, params = {}, sessionId) => new Promise((resolve, reject) => {
    const id = nextId++;
    pending.set(id, { resolve, reject });
    chrome.stdio[3].write(JSON.stringify({ id, method, params, sessionId }) + '\0');
  });
  const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

  try {
    for (let i = 0; i < shots.length; i += 2) {
      const page = shots[i], out = shots[i + 1];
      if (!fs.existsSync(path.join(root, page.replace(/[#?].*/, '')))) fail(`${page}: no such file in ${root}`);
      const { targetId } = await send('Target.createTarget', { url: 'about:blank' });
      const { sessionId } = await send('Target.attachToTarget', { targetId, flatten: true });
      const errors = [];
      listeners.length = 0;
      listeners.push((m) => {
        if (m.sessionId !== sessionId) return;
        if (m.method === 'Runtime.exceptionThrown') errors.push(m.params.exceptionDetails.text +
          ' ' + (m.params.exceptionDetails.exception ? m.params.exceptionDetails.exception.description : ''));
        if (m.method === 'Runtime.consoleAPICalled' && m.params.type === 'error')
          errors.push(m.params.args.map((a) => a.value || a.description).join(' '));
      });
      await send('Runtime.enable', {}, sessionId);
      await send('Emulation.setDeviceMetricsOverride', { width, height, deviceScaleFactor: 1, mobile: false }, sessionId);
      await send('Page.navigate', { url: `http://127.0.0.1:${port}/${page}` }, sessionId);
      const t0 = Date.now();
      let title = '';
      for (;;) {
        const r = await send('Runtime.evaluate', { expression: 'document.title', returnByValue: true }, sessionId);
        title = r.result.value || '';
        if (title.startsWith('ins viewer: ready')) break;
        if (title.startsWith('ins viewer: error')) fail(`${page}: ${title} ${errors.join('; ')}`);
        if (Date.now() - t0 > timeout) fail(`${page}: not ready after ${timeout / 1000} s (title '${title}') ${errors.join('; ')}`);
        await sleep(200);
      }
      await sleep(300); // a few more frames: an exception in the drawing loop fails the page too
      if (errors.length) fail(`${page}: ready, but the page threw: ${errors.join('; ')}`);
      const shot = await send('Page.captureScreenshot', { format: 'png' }, sessionId);
      fs.writeFileSync(out, Buffer.from(shot.data, 'base64'));
      console.log(`${page}: ready after ${((Date.now() - t0) / 1000).toFixed(1)} s, ${out}`);
      await send('Target.closeTarget', { targetId });
    }
    done = true;
    await send('Browser.close').catch(() => {});
    await Promise.race([gone, sleep(10000)]);
  } catch (e) {
    fail(e && e.message ? e.message : String(e));
  }
  server.close();
  process.exit(0);
});
