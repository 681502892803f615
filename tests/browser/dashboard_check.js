// Drives Debian's Chromium (playwright-core, no browser download) through qpriod's dashboard and prints what it
// observed as one JSON object on stdout; tests/integration/daemon_ui_browser_test.cpp decides what is right.
// Usage: node dashboard_check.js '<json: {base, chromium, modules, visits: [{name, path, width, height,
//        screenshot, expect_error, login_token, wrong_token_first, sort_tests_by, api_get, api_post,
//        tooltips: {chart, label, limit}, strip_fields: {"<url part>": ["field", ...]}, formats: {"fn": [args...]}}]}>'
// formats calls the page's own formatters (Q[fn](arg) for each arg) and reports what they print.
// strip_fields answers the page as a daemon from before those fields would: each named field is deleted from
// the objects of the JSON answer's `cycles` / `order` array of every API URL holding the part.
'use strict';
const path = require('path');

async function main() {
  const cfg = JSON.parse(process.argv[2]);
  const { chromium } = require(path.join(cfg.modules, 'playwright-core'));
  const browser = await chromium.launch({
    executablePath: cfg.chromium,
    headless: true,
    // Root in a container: Chromium's sandbox needs user namespaces it does not have there.
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage'],
  });
  const out = { visits: {} };
  try {
    for (const v of cfg.visits) {
      const context = await browser.newContext({ viewport: { width: v.width || 1280, height: v.height || 800 },
                                                 colorScheme: v.dark ? 'dark' : 'light' });
      const page = await context.newPage();
      const seen = { console_errors: [], failed_requests: [], http_errors: [], requests: 0 };
      page.on('console', (m) => { if (m.type() === 'error') seen.console_errors.push(m.text()); });
      page.on('pageerror', (e) => seen.console_errors.push('pageerror: ' + e.message));
      page.on('requestfailed', (r) => seen.failed_requests.push(r.url() + ' ' + (r.failure() ? r.failure().errorText : '')));
      page.on('response', (r) => { seen.requests++; if (r.status() >= 400) seen.http_errors.push(r.status() + ' ' + r.url()); });
      page.on('dialog', (d) => { seen.console_errors.push('dialog: ' + d.message()); d.dismiss(); });
      for (const [part, fields] of Object.entries(v.strip_fields || {})) {
        await page.route((url) => url.pathname.startsWith('/api/') && url.href.includes(part), async (route) => {
          const response = await route.fetch();
          const body = await response.json();
          for (const rows of [body.cycles, body.order]) {
            for (const row of Array.isArray(rows) ? rows : []) for (const f of fields) delete row[f];
          }
          await route.fulfill({ response, json: body });
        });
      }
      const t0 = Date.now();
      await page.goto(cfg.base + v.path, { waitUntil: 'load' });
      if (v.login_token !== undefined) {
        seen.login_url = page.url();
        if (v.wrong_token_first) {
          await page.fill('#token', 'not-the-token');
          await Promise.all([page.waitForNavigation(), page.click('button[type=submit]')]);
          seen.wrong_token_url = page.url();
          seen.wrong_token_message = await page.textContent('#login-error');
          seen.http_errors = [];  // the refused login is the point of this step
        }
        await page.fill('#token', v.login_token);
        await Promise.all([page.waitForNavigation(), page.click('button[type=submit]')]);
      }
      try {
        await page.waitForSelector(v.expect_error ? '.state.error' : 'body[data-loaded=true]', { timeout: 30000 });
      } catch (e) {
        seen.timeout = e.message.split('\n')[0];  // reported with whatever the page said meanwhile
      }
      await page.waitForLoadState('networkidle');
      seen.load_ms = Date.now() - t0;
      const nav = await page.evaluate(() => {
        const n = performance.getEntriesByType('navigation')[0];
        const res = performance.getEntriesByType('resource');
        const end = Math.max(n ? n.loadEventEnd : 0, ...res.map((r) => r.responseEnd));
        return { all_requests_done_ms: end, resources: res.length,
                 timings: res.map((r) => ({ name: r.name.replace(location.origin, ''), start: Math.round(r.startTime),
                                             end: Math.round(r.responseEnd) })) };
      });
      Object.assign(seen, nav);
      seen.url = page.url();
      seen.title = await page.title();
      seen.scroll_width = await page.evaluate(() => document.documentElement.scrollWidth);
      seen.errors_shown = await page.$$eval('.state.error', (els) => els.map((e) => e.textContent));
      seen.img_elements = await page.$$eval('img', (els) => els.length);
      seen.body_text = await page.evaluate(() => document.body.innerText);
      // The header's Log out link, once the page has found out whether the daemon has a login.
      await page.waitForSelector('body[data-auth]', { timeout: 10000 }).catch(() => {});
      seen.auth = await page.$eval('body', (b) => b.getAttribute('data-auth'));
      seen.logout_visible = await page.isVisible('header.top form[action="/ui/logout"]');
      seen.axes = await page.evaluate(() => {
        const out = {};
        if (!window.Chart) return out;
        for (const c of document.querySelectorAll('canvas[id]')) {
          const chart = Chart.getChart(c);
          if (!chart) continue;
          out[c.id] = {};
          for (const [id, scale] of Object.entries(chart.scales)) {
            out[c.id][id] = scale.ticks.map((t) => ({ value: t.value, label: Array.isArray(t.label) ? t.label.join(' ') : t.label }));
          }
        }
        return out;
      });
      if (v.formats) {
        seen.formats = await page.evaluate((f) => Object.fromEntries(Object.entries(f).map(([fn, args]) =>
          [fn, args.map((a) => Q[fn](a))])), v.formats);  // Q: common.js's global (a const, not on window)
      }
      seen.cards = await page.$$eval('.card', (els) => els.map((e) => [e.querySelector('.label').textContent,
                                                                        e.querySelector('.value').textContent]));
      const cells = (sel) => page.$$eval(sel, (rows) => rows.map((r) => Array.from(r.querySelectorAll('td'), (td) => td.textContent)));
      seen.next_rows = await cells('#next-body tr');
      seen.tests_table = await cells('#tests tbody tr');
      seen.subsets_rows = await cells('#subsets-body tr');
      seen.subsets_state = await page.$eval('#subsets .state', (e) => e.textContent).catch(() => null);
      seen.subsets_note = await page.$eval('#subsets-note', (e) => e.textContent).catch(() => null);
      seen.detection_hint = await page.$eval('#detection-hint', (e) => e.textContent).catch(() => null);
      seen.charts = await page.evaluate(() => {
        const out = {};
        if (!window.Chart) return out;
        for (const c of document.querySelectorAll('canvas[id]')) {
          const chart = Chart.getChart(c);
          if (!chart) continue;
          out[c.id] = chart.data.datasets.map((d) => ({ label: d.label, points: d.data.length,
            non_null: d.data.filter((p) => p && p.y !== null && p.y !== undefined).length,
            last: d.data.length ? d.data[d.data.length - 1] : null,
            // Small series in full, as [x, y]: what a test with a handful of cycles checks point by point.
            values: d.data.length <= 100 ? d.data.map((p) => [p.x, p.y]) : undefined }));
        }
        return out;
      });
      seen.next_tests = await page.$$eval('#next-body tr td.name', (els) => els.map((e) => e.textContent));
      seen.tests_rows = await page.$$eval('#tests tbody tr', (els) => els.length);
      seen.next_reasons = await page.$$eval('#next-body tr', (rows) => rows.map((r) =>
        Array.from(r.querySelectorAll('.tag.change'), (t) => t.textContent)));
      seen.next_hint = await page.$eval('#next-hint', (e) => e.textContent).catch(() => null);
      seen.change_hint = await page.$eval('#change-hint', (e) => e.textContent).catch(() => null);
      if (v.tooltips) {
        // The tooltip of every point of one dataset, as the chart would draw it on hover (it draws on the canvas).
        seen.tooltips = await page.evaluate(({ chart: id, label, limit }) => {
          const chart = Chart.getChart(document.getElementById(id));
          const di = chart ? chart.data.datasets.findIndex((d) => d.label === label) : -1;
          if (di < 0) return null;
          const tips = chart.getDatasetMeta(di).data.slice(0, limit || undefined).map((elem, index) => {
            chart.tooltip.setActiveElements([{ datasetIndex: di, index }], { x: elem.x, y: elem.y });
            chart.update();
            const t = chart.tooltip;
            return { title: t.title, lines: t.body.flatMap((b) => b.lines), footer: t.footer };
          });
          chart.tooltip.setActiveElements([], { x: 0, y: 0 });  // none left open for the screenshot
          chart.update();
          return tips;
        }, v.tooltips);
      }
      // What went wrong while the page loaded and was inspected, before any deliberate refusal below.
      seen.problems = { console_errors: seen.console_errors.slice(), failed_requests: seen.failed_requests.slice(),
                        http_errors: seen.http_errors.slice() };
      if (v.screenshot) await page.screenshot({ path: v.screenshot, fullPage: true });
      if (v.sort_tests_by) {
        await page.click('#tests th[data-key="' + v.sort_tests_by + '"]');
        seen.tests_first_after_sort = await page.$eval('#tests tbody tr td', (e) => e.textContent);
      }
      if (v.api_get) {
        seen.api_get = await page.evaluate(async (p) => { const r = await fetch(p); return r.status; }, v.api_get);
        seen.api_post = await page.evaluate(async (p) => {
          const r = await fetch(p, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"tests":["a"]}' });
          return r.status;
        }, v.api_post || v.api_get);
      }
      out.visits[v.name] = seen;
      await context.close();
    }
  } finally {
    await browser.close();
  }
  process.stdout.write(JSON.stringify(out));
}

main().catch((e) => { process.stderr.write(String(e && e.stack ? e.stack : e) + '\n'); process.exit(1); });
