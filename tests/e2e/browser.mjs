// Debian's Chromium, headless, as the e2e test and the web speed bench launch it (the
// flags of DESIGN.md: no GPU, no background traffic, never a downloaded browser).
import { chromium } from 'playwright-core';

export const launchChromium = () => chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--no-first-run'],
});
