// qprio dashboard: what every page shares. Fetching the JSON API (errors become exceptions with the API's own
// message), number formats, DOM building that only ever inserts text (names are data, never HTML), the
// loading / empty / error states, and chart colours from the stylesheet.
'use strict';

const Q = (() => {
  class ApiError extends Error {
    constructor(status, code, message) { super(message); this.status = status; this.code = code; }
  }

  async function api(path) {
    let res;
    try {
      res = await fetch(path, { credentials: 'same-origin', headers: { Accept: 'application/json' } });
    } catch (e) {
      throw new ApiError(0, 'network', 'qpriod does not answer (' + e.message + ')');
    }
    if (res.status === 401) {
      location.assign('/ui/login?next=' + encodeURIComponent(location.pathname + location.search));
      throw new ApiError(401, 'unauthorized', 'log in first');
    }
    const text = await res.text();
    let body = null;
    try { body = text ? JSON.parse(text) : null; } catch (e) { body = null; }
    if (!res.ok) {
      const err = body && body.error ? body.error : { code: 'http_' + res.status, message: 'HTTP ' + res.status };
      throw new ApiError(res.status, err.code, err.message);
    }
    return body;
  }

  // el('td', {class: 'num'}, 'text', child): attributes set as attributes, children as text nodes or elements.
  function el(tag, attrs, ...children) {
    const node = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === null || v === undefined || v === false) continue;
      node.setAttribute(k, v === true ? '' : String(v));
    }
    for (const c of children) {
      if (c === null || c === undefined) continue;
      node.append(c instanceof Node ? c : document.createTextNode(String(c)));
    }
    return node;
  }

  function clear(node) { while (node.firstChild) node.removeChild(node.firstChild); return node; }

  function fmt3(x) { return x === null || x === undefined || Number.isNaN(x) ? '–' : Number(x).toFixed(3); }
  function fmtInt(x) { return x === null || x === undefined ? '–' : Number(x).toLocaleString('en-US'); }
  function fmtPct(x) { return x === null || x === undefined ? '–' : (100 * x).toFixed(1) + '%'; }

  // "1 run", "5 runs": every count a sentence shows goes through here.
  function plural(n, one, many) { return fmtCount(n) + ' ' + (n === 1 ? one : (many || one + 's')); }
  function fmtCount(n) { return Number.isInteger(n) ? Number(n).toLocaleString('en-US') : String(n); }

  // Seconds as people read them: 3 ms, 0.42 s, 12.3 s, 1m 12s, 2h 05m, 3 d 04h.
  function fmtSeconds(s) {
    if (s === null || s === undefined || Number.isNaN(s)) return '–';
    if (s === 0) return '0 s';
    if (s < 1) {
      const ms = s * 1000;
      return (ms < 10 ? ms.toFixed(ms < 1 ? 2 : 1).replace(/\.?0+$/, '') : String(Math.round(ms))) + ' ms';
    }
    if (s < 10) return s.toFixed(2).replace(/\.?0+$/, '') + ' s';
    if (s < 60) return s.toFixed(1) + ' s';
    const total = Math.round(s);
    const d = Math.floor(total / 86400), h = Math.floor(total / 3600), m = Math.floor((total % 3600) / 60), sec = total % 60;
    if (d >= 2) return d + ' d ' + String(h % 24).padStart(2, '0') + 'h';
    if (h > 0) return h + 'h ' + String(m).padStart(2, '0') + 'm';
    return m + 'm ' + sec + 's';
  }

  // The round durations a time axis may put ticks on, in seconds, and their compact labels ("30 s", "2 h").
  const UNITS = [[86400, 'd'], [3600, 'h'], [60, 'min'], [1, 's'], [0.001, 'ms']];
  const ROUND_SECONDS = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 30, 60, 120, 300, 600,
                         1800, 3600, 7200, 21600, 43200, 86400, 172800, 604800, 2592000, 8640000, 31536000];
  function fmtDuration(s) {
    if (!(s > 0)) return '0 s';
    const [size, unit] = UNITS.find(([u]) => s >= u * 0.9995) || UNITS[UNITS.length - 1];
    const v = s / size;
    return String(Math.abs(v - Math.round(v)) < 0.005 ? Math.round(v) : Number(v.toFixed(1))) + ' ' + unit;
  }
  // Ticks for a logarithmic time axis from min to max (> 0): round durations, about evenly spaced in log,
  // at most `most` of them; past a year, powers of ten of years.
  function durationTicks(min, max, most) {
    const lo = Math.max(min, 1e-3), hi = Math.max(max, lo);
    const cands = ROUND_SECONDS.slice();
    for (let y = 10; cands[cands.length - 1] < hi; y *= 10) cands.push(31536000 * y);
    const inside = cands.filter((c) => c >= lo * 0.9999 && c <= hi * 1.0001);
    const gap = (Math.log10(hi) - Math.log10(lo)) / Math.max(1, (most || 8) - 1) * 0.8;
    const out = [];
    for (const c of inside) if (!out.length || Math.log10(c) - Math.log10(out[out.length - 1]) >= gap) out.push(c);
    return out;
  }

  // When a test last failed, counted in its own runs (0: its last run): one wording for every table.
  function runsAgo(v) {
    if (v === null || v === undefined) return 'never';
    return v === 0 ? 'on its last run' : plural(v, 'run') + ' ago';
  }

  // A cycle id as an axis label: long ids (commit hashes, "build-…") shortened with an ellipsis.
  function shortId(id, most) {
    const s = String(id);
    const n = most || 12;
    return s.length > n ? s.slice(0, n - 1) + '…' : s;
  }

  function fmtAgo(ms) {
    if (ms === null || ms === undefined) return '–';
    const d = Math.max(0, (Date.now() - ms) / 1000);
    if (d < 60) return 'just now';
    if (d < 3600) return Math.floor(d / 60) + ' min ago';
    if (d < 86400) return Math.floor(d / 3600) + ' h ago';
    return Math.floor(d / 86400) + ' days ago';
  }

  function state(container, kind, ...parts) {
    clear(container);
    container.append(el('div', { class: 'state ' + kind, role: kind === 'error' ? 'alert' : 'status' }, ...parts));
  }
  const loading = (c, what) => state(c, 'loading', 'Loading ' + (what || '') + '…');
  const empty = (c, ...parts) => state(c, 'empty', ...parts);
  const error = (c, e) => state(c, 'error', 'Could not load: ' + (e && e.message ? e.message : String(e)));

  // A message with `code` spans: msg('no cycles yet: post one with ', code('qprio record')).
  const code = (t) => el('code', {}, t);

  function color(name) { return getComputedStyle(document.documentElement).getPropertyValue('--' + name).trim(); }

  // Mean of the last `w` non-null values at each index (null until one exists).
  function rolling(values, w) {
    const out = []; const win = [];
    let sum = 0;
    for (const v of values) {
      if (v !== null && v !== undefined) { win.push(v); sum += v; if (win.length > w) sum -= win.shift(); }
      out.push(win.length ? sum / win.length : null);
    }
    return out;
  }

  function chartDefaults() {
    if (!window.Chart) return;
    Chart.defaults.color = color('muted');
    Chart.defaults.borderColor = color('grid');
    Chart.defaults.font.family = getComputedStyle(document.body).fontFamily;
    Chart.defaults.animation = false;
    Chart.defaults.maintainAspectRatio = false;
    Chart.defaults.responsive = true;
  }

  // The header's "Log out" is hidden until the daemon is known to have a login: without a token /ui/login
  // sends the browser straight on (redirected to a page), with one it answers the login page itself. A page
  // shown with a token configured has a session, so the link is right exactly then. body[data-auth] says
  // when this is settled.
  async function logoutLink() {
    const form = document.querySelector('header.top form[action="/ui/logout"]');
    let auth = 'none';
    try {
      const res = await fetch('/ui/login', { credentials: 'same-origin', cache: 'no-store' });
      await res.text();  // read to the end: an unread body keeps the request open
      if (res.ok && !res.redirected) auth = 'token';
    } catch (e) {
      auth = 'unknown';  // qpriod does not answer: the page's own requests say so
    }
    if (form) form.hidden = auth !== 'token';
    document.body.setAttribute('data-auth', auth);
  }
  if (document.querySelector('header.top')) logoutLink();

  function projectFromPath() {
    const parts = location.pathname.split('/');
    return parts.length >= 4 ? decodeURIComponent(parts[3]) : '';
  }

  // Sortable table: columns [{key, label, num, fmt, get}], rows of objects; a click on a header sorts.
  function sortableTable(container, columns, rows, initial) {
    let sortKey = initial ? initial.key : columns[0].key;
    let desc = initial ? !!initial.desc : false;
    const table = el('table');
    const thead = el('thead');
    const tbody = el('tbody');
    const headRow = el('tr');
    const ths = columns.map((c) => {
      const th = el('th', { class: 'sortable' + (c.num ? ' num' : ''), scope: 'col', 'data-key': c.key }, c.label);
      th.addEventListener('click', () => {
        if (sortKey === c.key) desc = !desc; else { sortKey = c.key; desc = !!c.num; }
        render();
      });
      headRow.append(th);
      return th;
    });
    thead.append(headRow);
    table.append(thead, tbody);
    const value = (c, r) => (c.get ? c.get(r) : r[c.key]);
    function render() {
      const col = columns.find((c) => c.key === sortKey);
      const sorted = rows.slice().sort((a, b) => {
        const x = value(col, a), y = value(col, b);
        if (x === y) return 0;
        if (x === null || x === undefined) return 1;   // missing values last either way
        if (y === null || y === undefined) return -1;
        const cmp = typeof x === 'number' ? x - y : String(x) < String(y) ? -1 : 1;
        return desc ? -cmp : cmp;
      });
      clear(tbody);
      for (const r of sorted) {
        tbody.append(el('tr', {}, ...columns.map((c) => {
          const v = value(c, r);
          return el('td', { class: c.num ? 'num' : (c.name ? 'name' : null) }, c.fmt ? c.fmt(v, r) : (v === null || v === undefined ? '–' : v));
        })));
      }
      ths.forEach((th) => th.classList.remove('sorted-asc', 'sorted-desc'));
      const current = ths[columns.indexOf(col)];
      current.classList.add(desc ? 'sorted-desc' : 'sorted-asc');
    }
    render();
    clear(container).append(el('div', { class: 'table-wrap' }, table));
  }

  return { api, el, clear, fmt3, fmtInt, fmtPct, fmtSeconds, fmtDuration, durationTicks, plural, runsAgo, shortId, fmtAgo,
           loading, empty, error, code, color, rolling, chartDefaults, projectFromPath, sortableTable, ApiError };
})();
