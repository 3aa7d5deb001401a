// Screenshot the rerun web viewer serving a recording (see scripts/screenshot/README.md):
//   node shoot.js OUT.png [WIDTH HEIGHT WAIT_S [CLICK_X CLICK_Y]]
// Needs `rerun --web-viewer --bind 127.0.0.1 FILE.rrd` running (page :9090, gRPC :9876),
// Debian's chromium and `npm install playwright-core` (no browser download). CLICK_X/Y, when
// given, are clicked after the wait (a view's maximise button, say) and the shot taken 3 s on.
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
  await page.goto('http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9876%2Fproxy');
  await page.waitForTimeout(1000 * +wait);
  if (cx !== undefined) {
    await page.mouse.click(+cx, +cy);
    await page.waitForTimeout(3000);
  }
  await page.screenshot({ path: out });
  await browser.close();
})();
