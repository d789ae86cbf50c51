// Debian's Chromium, headless, as the e2e test and the web speed bench launch it (the
// flags of DESIGN.md: no GPU, no background traffic, never a downloaded browser), and
// what both wait on.
import { chromium } from 'playwright-core';

export const launchChromium = () => chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--no-first-run'],
});

// window.dvrIdle() in every page it opens: the DVR's last frame was a full one at the
// canvas's size, nothing is in flight or waiting, and no long operation is running.
export const defineDvrIdle = (page) => page.addInitScript(() => {
  window.dvrIdle = () => {
    const d = window.cbrtf?.dvr;
    const c = document.querySelector('#dvr');
    return d && !d.inFlight && !d.pending && c.dataset.lastFrame === 'full' && c.dataset.frameSize === `${c.width}x${c.height}` &&
      !document.querySelector('#status').classList.contains('busy');
  };
});
