import fs from 'node:fs';
import http from 'node:http';
import { chromium } from 'playwright-core';
const html = fs.readFileSync('/tmp/glfloor/index.html');
const server = http.createServer((req, res) => { res.writeHead(200, {'content-type':'text/html'}); res.end(html); }).listen(18999);
const foreign = new Set(fs.readdirSync('/proc').filter((d) => /^[0-9]+$/.test(d)));
function cpu() { const out = {}; for (const pid of fs.readdirSync('/proc').filter((d) => /^[0-9]+$/.test(d) && !foreign.has(d))) { let cmd; try { cmd = fs.readFileSync(`/proc/${pid}/cmdline`, 'utf8'); } catch { continue; } if (!cmd.includes('chromium')) continue; const m = cmd.match(/--type=([a-z-]+)/); const type = m ? m[1] : 'browser'; let stat; try { stat = fs.readFileSync(`/proc/${pid}/stat`, 'utf8'); } catch { continue; } const f = stat.slice(stat.lastIndexOf(')') + 2).split(' '); out[type] = (out[type] || 0) + (Number(f[11]) + Number(f[12])) / 100; } return out; }
const extra = (process.env.FLAGS || '').split(' ').filter(Boolean);
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu-compositing', ...extra] });
const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
const page = await ctx.newPage();
await page.goto('http://127.0.0.1:18999/' + (process.env.Q || ''));
await new Promise(r => setTimeout(r, 1500));
const a = await page.evaluate(() => window.frames_); const ca = cpu(); const t0 = Date.now();
await new Promise(r => setTimeout(r, 5000));
const b = await page.evaluate(() => window.frames_); const cb = cpu(); const fr = b - a;
console.log(`fps ${(fr / ((Date.now() - t0) / 1000)).toFixed(1)} gpu ${(((cb['gpu-process'] || 0) - (ca['gpu-process'] || 0)) * 1000 / fr).toFixed(1)} ms/frame renderer ${(((cb.renderer || 0) - (ca.renderer || 0)) * 1000 / fr).toFixed(1)}`);
await browser.close(); server.close();
