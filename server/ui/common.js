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

  // Seconds as people read them: 0.42 s, 12.3 s, 1m 12s, 2h 05m.
  function fmtSeconds(s) {
    if (s === null || s === undefined || Number.isNaN(s)) return '–';
    if (s < 10) return s.toFixed(2).replace(/\.?0+$/, '') + ' s';
    if (s < 60) return s.toFixed(1) + ' s';
    const total = Math.round(s);
    const h = Math.floor(total / 3600), m = Math.floor((total % 3600) / 60), sec = total % 60;
    if (h > 0) return h + 'h ' + String(m).padStart(2, '0') + 'm';
    return m + 'm ' + sec + 's';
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

  return { api, el, clear, fmt3, fmtInt, fmtPct, fmtSeconds, fmtAgo, loading, empty, error, code, color, rolling,
           chartDefaults, projectFromPath, sortableTable, ApiError };
})();
