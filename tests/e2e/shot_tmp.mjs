import { chromium } from 'playwright-core';
import { spawn } from 'node:child_process';
const port = 18900 + Math.floor(Math.random()*50);
const server = spawn('/work/main/target/release/imulab-serve', ['--port', String(port), '--dir', process.env.DIST || '/work/main/web/dist'], { stdio: 'ignore' });
await new Promise(r => setTimeout(r, 800));
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-gpu-compositing'] });
const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
page.on('console', m => console.log('console', m.type(), m.text().slice(0, 300)));
page.on('pageerror', e => console.log('pageerror', String(e).slice(0, 500)));
await page.goto(`http://127.0.0.1:${port}/${process.env.QUERY || ''}`);
await new Promise(r => setTimeout(r, Number(process.env.WAIT || 5000)));
if (process.env.EVAL) console.log('eval', JSON.stringify(await page.evaluate(process.env.EVAL)).slice(0, 2000));
await page.screenshot({ path: process.env.OUT || '/tmp/shot/shot.png' });
console.log('status', JSON.stringify(await page.evaluate(() => window.imulab && window.imulab.status())).slice(0, 600));
await browser.close(); server.kill();
