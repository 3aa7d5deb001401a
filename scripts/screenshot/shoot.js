// Screenshot the rerun web viewer showing a recording:
//   node shoot.js OUT.png [WIDTH HEIGHT WAIT_S [CLICK_X CLICK_Y]]
// The viewer from `rerun --serve-web --bind 127.0.0.1` (page :9090) and the recording from
// RRD_URL (say `RRD_URL=http://127.0.0.1:8000/d.rrd`, served with CORS by `python3
// scripts/screenshot/serve_rrd.py` in its folder); without RRD_URL, the gRPC proxy of
// `rerun --web-viewer --bind 127.0.0.1 FILE.rrd` (in rerun 0.36.3 that server keeps a core
// busy, which slows the page's loading on a 2-core machine). Needs Debian's chromium and
// `npm install playwright-core` (no browser download). CLICK_X/Y, when given, are clicked
// after the wait (a view's maximise button, a time on the timeline) and the shot taken 3 s on.
const { chromium } = require('playwright-core');
(async () => {
  const [out, w = '1600', h = '1000', wait = '25', cx, cy] = process.argv.slice(2);
  const browser = await chromium.launch({
    executablePath: '/usr/bin/chromium',
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--ignore-gpu-blocklist', '--disable-quic', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
  });
  const page = await browser.newPage({ viewport: { width: +w, height: +h } });
  const src = process.env.RRD_URL || 'rerun+http://127.0.0.1:9876/proxy';
  await page.goto('http://127.0.0.1:9090/?url=' + encodeURIComponent(src));
  await page.waitForTimeout(1000 * +wait);
  if (cx !== undefined) {
    await page.mouse.click(+cx, +cy);
    await page.waitForTimeout(3000);
  }
  await page.screenshot({ path: out });
  await browser.close();
})();
