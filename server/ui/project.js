// Project page: quality per cycle (APFDc / APFD), first-failure time, detection curve, the next order with
// its reasons, per-test history and the model. Every figure comes from the /api/v1 JSON of this project.
'use strict';
(() => {
  const project = Q.projectFromPath();
  const base = '/api/v1/projects/' + encodeURIComponent(project);
  const { el } = Q;
  const ROLL = 20;
  document.getElementById('title').textContent = project;
  document.title = project + ' · qprio';
  Q.chartDefaults();
  const charts = {};

  function draw(id, config) {
    if (charts[id]) charts[id].destroy();
    charts[id] = new Chart(document.getElementById(id), config);
    return charts[id];
  }

  // Replaces a chart box's content with a state; the canvas is put back when there is data again.
  function boxState(boxId, canvasId, fn) {
    const box = document.getElementById(boxId);
    if (charts[canvasId]) { charts[canvasId].destroy(); delete charts[canvasId]; }
    fn(box);
    return box;
  }
  function ensureCanvas(boxId, canvasId) {
    const box = document.getElementById(boxId);
    if (!document.getElementById(canvasId)) Q.clear(box).append(el('canvas', { id: canvasId }));
  }

  const noCycles = (box) => Q.empty(box, 'No cycles yet: post one with ', Q.code('qprio record --server URL --project ' + project + ' --cycle ID junit.xml'), '.');

  async function summary() {
    const box = document.getElementById('summary');
    try {
      const s = await Q.api(base);
      const e = s.evaluation;
      const card = (label, value, sub) => el('div', { class: 'card' }, el('div', { class: 'label' }, label),
                                             el('div', { class: 'value' }, value), sub ? el('div', { class: 'sub' }, sub) : null);
      Q.clear(box).append(
        card('Cycles', Q.fmtInt(s.cycles), s.last_cycle === null ? 'none yet' : 'last: ' + s.last_cycle),
        card('Tests', Q.fmtInt(s.tests)), card('Failing results', Q.fmtInt(s.failures)),
        card('Mean APFDc qprio', Q.fmt3(e.mean_apfdc), 'baseline ' + Q.fmt3(e.mean_baseline_apfdc)),
        card('Mean APFD qprio', Q.fmt3(e.mean_apfd), 'baseline ' + Q.fmt3(e.mean_baseline_apfd)),
        card('Model version', Q.fmtInt(s.model_version)));
      return true;
    } catch (e) {
      Q.error(box, e);
      return false;
    }
  }

  let seriesRows = [];
  let cycleOf = new Map();  // seq -> the cycle id users know it by
  let metric = 'apfdc';

  // The per-cycle charts are drawn by sequence number (even spacing, one point per cycle) but labelled with
  // the cycle ids: the ticks, and every tooltip's title.
  const cycleLabel = (seq) => (cycleOf.has(seq) ? Q.shortId(cycleOf.get(seq)) : '');
  const cycleAxis = () => ({ type: 'linear', title: { display: true, text: 'cycle' },
                             ticks: { precision: 0, maxRotation: 0, autoSkipPadding: 12, callback: cycleLabel } });
  const cycleTitle = (items) => (items.length && cycleOf.has(items[0].parsed.x) ? 'cycle ' + cycleOf.get(items[0].parsed.x) : '');

  // What a cycle's change did, read leniently: a daemon from before changed files answers neither field,
  // and a cycle without changed files has change_moved_order null.
  const filesOf = (r) => (Number.isInteger(r.changed_files) && r.changed_files > 0 ? r.changed_files : 0);
  const movedOf = (r) => r.change_moved_order === true;

  // The changed-file bars (right axis) and a triangle on top of each bar whose change moved the order.
  function changeDatasets() {
    const changed = seriesRows.filter((r) => filesOf(r) > 0);
    if (!changed.length) return [];
    const bar = (r) => ({ x: r.seq, y: filesOf(r) });
    return [
      { kind: 'files', type: 'bar', label: 'files changed (right axis)', data: changed.map(bar), yAxisID: 'files', order: 1,
        backgroundColor: Q.color('change-fill'), borderColor: Q.color('change'), borderWidth: 0, barPercentage: 1, categoryPercentage: 1,
        maxBarThickness: 8, minBarLength: 2 },
      { kind: 'moved', label: 'the change moved the order', data: changed.filter(movedOf).map(bar), yAxisID: 'files', showLine: false,
        pointStyle: 'triangle', pointRadius: 5, borderColor: Q.color('change'), backgroundColor: Q.color('change') },
    ];
  }

  // The right axis: the bars stay in the lower part of the chart, below most scores.
  function filesAxis() {
    const most = Math.max(1, ...seriesRows.map(filesOf));
    return { type: 'linear', position: 'right', min: 0, max: Math.ceil(most * 2.5), grid: { drawOnChartArea: false },
             title: { display: true, text: 'files changed' },
             ticks: { precision: 0, callback: (v) => (v <= most ? Q.fmtInt(v) : '') } };
  }

  function changeHint() {
    const hint = document.getElementById('change-hint');
    const changed = seriesRows.filter((r) => filesOf(r) > 0);
    if (!changed.length) {
      Q.clear(hint).append('No cycle here carried changed files, so the change evidence has not been used yet (',
                           Q.code('changed_files'), ' on POST …/cycles or …/prioritize).');
      return;
    }
    const moved = changed.filter(movedOf).length;
    hint.textContent = 'Bars: the files each cycle\'s change touched (right axis); ▲ the change evidence moved the order ' +
      'the cycle was evaluated with. ' + changed.length + ' of ' + seriesRows.length + ' cycles carried changed files; ' +
      'the change moved the order in ' + moved + '.';
  }

  function qualityLabel(c) {
    const kind = c.dataset.kind;
    if (kind === 'nofail') return 'no failures';
    if (kind === 'files') return 'files changed: ' + Q.fmtInt(c.parsed.y);
    if (kind === 'moved') return 'the change moved the order';
    return c.dataset.label + ': ' + Q.fmt3(c.parsed.y);
  }

  // Every tooltip of a cycle says what its change did (nothing for a cycle without changed files).
  function qualityFooter(items) {
    const row = items.length ? seriesRows.find((r) => r.seq === items[0].parsed.x) : null;
    if (!row || !filesOf(row)) return '';
    return [Q.fmtInt(filesOf(row)) + (filesOf(row) === 1 ? ' file' : ' files') + ' changed',
            movedOf(row) ? 'the change moved the order' : 'the change left the order as it was'];
  }

  function qualityChart() {
    changeHint();
    if (!seriesRows.length) { boxState('quality', 'quality-chart', noCycles); return; }
    ensureCanvas('quality', 'quality-chart');
    const key = metric, bkey = 'baseline_' + metric;
    const label = metric === 'apfdc' ? 'APFDc' : 'APFD';
    const xs = seriesRows.map((r) => r.seq);
    const q = seriesRows.map((r) => r[key]);
    const b = seriesRows.map((r) => r[bkey]);
    const pts = (ys) => xs.map((x, i) => ({ x, y: ys[i] }));
    const noFail = seriesRows.filter((r) => r.failures === 0).map((r) => ({ x: r.seq, y: -0.04 }));
    const change = changeDatasets();
    const scales = { x: cycleAxis(),
                     y: { min: -0.06, max: 1, title: { display: true, text: label }, ticks: { callback: (v) => (v < 0 ? '' : v.toFixed(1)) } } };
    if (change.length) scales.files = filesAxis();
    draw('quality-chart', {
      type: 'line',
      data: { datasets: [
        { label: 'qprio ' + label, data: pts(q), showLine: false, pointRadius: 2, borderColor: Q.color('qprio'), backgroundColor: Q.color('qprio') },
        { label: 'baseline ' + label, data: pts(b), showLine: false, pointRadius: 2, borderColor: Q.color('baseline'), backgroundColor: Q.color('baseline') },
        { label: 'qprio, rolling mean', data: pts(Q.rolling(q, ROLL)), pointRadius: 0, borderWidth: 2, borderColor: Q.color('qprio'), spanGaps: true },
        { label: 'baseline, rolling mean', data: pts(Q.rolling(b, ROLL)), pointRadius: 0, borderWidth: 2, borderDash: [6, 4], borderColor: Q.color('baseline'), spanGaps: true },
        { kind: 'nofail', label: 'cycle without failures (not scored)', data: noFail, showLine: false, pointStyle: 'line', pointRadius: 4, borderColor: Q.color('nofail'), backgroundColor: Q.color('nofail') },
        ...change,
      ] },
      options: {
        parsing: false, normalized: true,
        interaction: { mode: 'nearest', intersect: false },
        scales,
        plugins: { tooltip: { callbacks: { label: qualityLabel, footer: qualityFooter, title: cycleTitle } } },
      },
    });
  }

  function firstFailureChart() {
    const failing = seriesRows.filter((r) => r.failures > 0);
    if (!seriesRows.length) { boxState('first-failure', 'first-failure-chart', noCycles); return; }
    if (!failing.length) { boxState('first-failure', 'first-failure-chart', (box) => Q.empty(box, 'No failing cycle yet: nothing to find.')); return; }
    ensureCanvas('first-failure', 'first-failure-chart');
    const pts = (k) => failing.map((r) => ({ x: r.seq, y: r[k] }));
    draw('first-failure-chart', {
      type: 'line',
      data: { datasets: [
        { label: 'qprio', data: pts('first_failure_seconds'), pointRadius: 1.5, borderWidth: 1.5, borderColor: Q.color('qprio'), backgroundColor: Q.color('qprio') },
        { label: 'baseline', data: pts('baseline_first_failure_seconds'), pointRadius: 1.5, borderWidth: 1.5, borderColor: Q.color('baseline'), backgroundColor: Q.color('baseline') },
        { label: 'total cycle time', data: pts('cycle_seconds'), pointRadius: 0, borderWidth: 1, borderColor: Q.color('total'), borderDash: [3, 3] },
      ] },
      options: {
        parsing: false, normalized: true, interaction: { mode: 'nearest', intersect: false },
        scales: { x: cycleAxis(),
                  // Logarithmic: a first failure after seconds and a cycle of hours share one chart; its ticks
                  // sit on round durations (1 s, 10 s, 2 min, 30 min, 6 h, ...) rather than on powers of ten.
                  y: { type: 'logarithmic', title: { display: true, text: 'test time (log scale)' },
                       afterBuildTicks: (axis) => { axis.ticks = Q.durationTicks(axis.min, axis.max, 8).map((value) => ({ value })); },
                       ticks: { autoSkip: false, callback: (v) => Q.fmtDuration(v) } } },
        plugins: { tooltip: { callbacks: { title: cycleTitle, label: (c) => c.dataset.label + ': ' + Q.fmtSeconds(c.parsed.y) } } },
      },
    });
  }

  async function series() {
    Q.loading(document.getElementById('quality'), 'cycles');
    Q.loading(document.getElementById('first-failure'), 'cycles');
    try {
      seriesRows = (await Q.api(base + '/series?limit=1000')).cycles;
      cycleOf = new Map(seriesRows.map((r) => [r.seq, r.cycle]));
    } catch (e) {
      boxState('quality', 'quality-chart', (box) => Q.error(box, e));
      boxState('first-failure', 'first-failure-chart', (box) => Q.error(box, e));
      return;
    }
    const evaluated = seriesRows.length, failing = seriesRows.filter((r) => r.failures > 0).length;
    document.getElementById('quality-hint').textContent =
      Q.plural(evaluated, 'evaluated cycle') + ', ' + Q.fmtInt(failing) + ' with failures (only those are scored; the others are marked at the bottom). ' +
      'Rolling means over ' + ROLL + ' scored cycles; the baseline is the latest_failure rule on the same history.';
    qualityChart();
    firstFailureChart();
  }

  for (const m of ['apfdc', 'apfd']) {
    document.getElementById('tab-' + m).addEventListener('click', () => {
      metric = m;
      for (const n of ['apfdc', 'apfd']) document.getElementById('tab-' + n).setAttribute('aria-selected', String(n === m));
      qualityChart();
    });
  }

  async function detection() {
    const n = document.getElementById('detection-n').value;
    const hint = document.getElementById('detection-hint');
    hint.textContent = '';
    boxState('detection', 'detection-chart', (box) => Q.loading(box, 'detection curve'));
    let d;
    try {
      d = await Q.api(base + '/detection?cycles=' + encodeURIComponent(n));
    } catch (e) {
      boxState('detection', 'detection-chart', (box) => Q.error(box, e));
      return;
    }
    if (!d.cycles) {
      boxState('detection', 'detection-chart', (box) => Q.empty(box, 'No failing cycle recorded yet: the curve needs failures to find.'));
      return;
    }
    hint.textContent = '(' + Q.plural(d.cycles, 'cycle') + ', ' + Q.plural(d.failures, 'failure') + ')';
    ensureCanvas('detection', 'detection-chart');
    const pts = (a) => a.map(([x, y]) => ({ x, y }));
    draw('detection-chart', {
      type: 'line',
      data: { datasets: [
        { label: 'qprio', data: pts(d.qprio), pointRadius: 0, borderWidth: 2, borderColor: Q.color('qprio') },
        { label: 'baseline', data: pts(d.baseline), pointRadius: 0, borderWidth: 2, borderColor: Q.color('baseline'), borderDash: [6, 4] },
        { label: 'optimal', data: pts(d.optimal), pointRadius: 0, borderWidth: 1.5, borderColor: Q.color('optimal') },
      ] },
      options: {
        parsing: false, interaction: { mode: 'index', intersect: false },
        scales: { x: { type: 'linear', min: 0, max: 1, title: { display: true, text: 'share of test time spent' }, ticks: { callback: (v) => Math.round(v * 100) + '%' } },
                  y: { min: 0, max: 1, title: { display: true, text: 'share of failures found' }, ticks: { callback: (v) => Math.round(v * 100) + '%' } } },
        plugins: { tooltip: { callbacks: { title: (items) => items.length ? Q.fmtPct(items[0].parsed.x) + ' of the time' : '',
                                           label: (c) => c.dataset.label + ': ' + Q.fmtPct(c.parsed.y) + ' of failures' } } },
      },
    });
  }
  document.getElementById('detection-n').addEventListener('change', detection);

  async function nextOrder() {
    const box = document.getElementById('next');
    Q.loading(box, 'the next order');
    let n;
    try {
      n = await Q.api(base + '/next?limit=50');
    } catch (e) {
      Q.error(box, e);
      return;
    }
    if (!n.order.length) { noCycles(box); return; }
    // Runs since its last failure, counted and worded as the tests table does (not last_failure_cycles_ago:
    // a test that did not run in a cycle would read differently in the two tables).
    const lastFailure = (t) => (t.runs_since_failure === undefined ? null : t.runs_since_failure);
    const tags = (t) => {
      const out = [];
      if (t.new_test) out.push(el('span', { class: 'tag new' }, 'new test'));
      if (lastFailure(t) !== null) {
        out.push(el('span', { class: 'tag fail' }, 'failed ' + Q.runsAgo(lastFailure(t))));
      } else if (!t.new_test) {
        out.push(el('span', { class: 'tag' }, 'never failed'));
      }
      if (t.failures_last_10 > 0) out.push(el('span', { class: 'tag fail' }, Q.plural(t.failures_last_10, 'failure') + ' in its last 10 runs'));
      if (t.flaky_runs > 0) out.push(el('span', { class: 'tag flaky' }, 'flaky in ' + Q.plural(t.flaky_runs, 'run')));
      // What the pending change says of the test, in the daemon's own words (text only; none from older daemons).
      for (const r of Array.isArray(t.reasons) ? t.reasons : []) out.push(el('span', { class: 'tag change' }, r));
      return el('span', {}, ...out);
    };
    const head = el('tr', {}, el('th', { class: 'num' }, '#'), el('th', {}, 'Test'), el('th', {}, 'Why here'),
                    el('th', { class: 'num' }, 'Last failure'), el('th', { class: 'num' }, 'Failures / 10'),
                    el('th', { class: 'num' }, 'Flaky runs'), el('th', { class: 'num' }, 'Expected duration'));
    const body = el('tbody', { id: 'next-body' });
    n.order.forEach((t, i) => body.append(el('tr', {},
      el('td', { class: 'num' }, i + 1), el('td', { class: 'name' }, t.test), el('td', {}, tags(t)),
      el('td', { class: 'num last-failure' }, Q.runsAgo(lastFailure(t))),
      el('td', { class: 'num' }, t.failures_last_10), el('td', { class: 'num' }, t.flaky_runs),
      el('td', { class: 'num' }, Q.fmtSeconds(t.expected_duration)))));
    const change = n.changed_files > 0
      ? ' Ranked with the ' + Q.fmtInt(n.changed_files) + (n.changed_files === 1 ? ' file' : ' files') + ' the pending cycle' +
        (n.pending_cycle ? ' ' + n.pending_cycle : '') + ' changed.'
      : '';
    Q.clear(box).append(el('p', { class: 'hint', id: 'next-hint' }, 'Model version ' + n.model_version + '; ' + Q.plural(n.tests, 'test') + ' of the last 10 cycles ranked.' + change),
                        el('div', { class: 'table-wrap' }, el('table', {}, el('thead', {}, head), body)));
  }

  async function tests() {
    const box = document.getElementById('tests');
    Q.loading(box, 'tests');
    let t;
    try {
      t = await Q.api(base + '/tests?sort=failure_rate&limit=10000');
    } catch (e) {
      Q.error(box, e);
      return;
    }
    if (!t.tests.length) { noCycles(box); return; }
    Q.sortableTable(box, [
      { key: 'test', label: 'Test', name: true },
      { key: 'runs', label: 'Runs', num: true, fmt: Q.fmtInt },
      { key: 'failures', label: 'Failures', num: true, fmt: Q.fmtInt },
      { key: 'failure_rate', label: 'Failure rate', num: true, fmt: Q.fmt3 },
      { key: 'flaky_runs', label: 'Flaky runs', num: true, fmt: Q.fmtInt },
      { key: 'runs_since_failure', label: 'Last failure', num: true,
        fmt: (v, r) => Q.runsAgo(v) + (v === null || r.last_failure_cycle === null ? '' : ' (' + r.last_failure_cycle + ')') },
      { key: 'expected_duration', label: 'Expected duration', num: true, fmt: Q.fmtSeconds },
    ], t.tests, { key: 'failure_rate', desc: true });
    if (t.total > t.tests.length) {
      box.prepend(el('p', { class: 'hint' }, 'The ' + Q.fmtInt(t.tests.length) + ' tests with the highest failure rate of ' + Q.fmtInt(t.total) + '.'));
    }
  }

  async function model() {
    const box = document.getElementById('model');
    Q.loading(box, 'the model');
    try {
      const m = await Q.api(base + '/model');
      const kv = (k, v) => [el('dt', {}, k), el('dd', {}, v)];
      const hp = Object.entries(m.hyperparameters).flatMap(([k, v]) => kv(k, typeof v === 'number' && !Number.isInteger(v) ? Q.fmt3(v) : String(v)));
      Q.clear(box).append(el('div', { class: 'grid2' },
        el('dl', { class: 'kv' }, ...kv('version', Q.fmtInt(m.model_version)), ...kv('cycles learned', Q.fmtInt(m.cycles_seen)),
           ...kv('failing cycles learned', Q.fmtInt(m.failing_cycles)), ...kv('pairs trained', Q.fmtInt(m.pairs_trained)),
           ...kv('tests with history', Q.fmtInt(m.known_tests))),
        el('dl', { class: 'kv' }, ...hp)));
    } catch (e) {
      Q.error(box, e);
    }
  }

  (async () => {
    if (!(await summary())) {
      // Unknown project or no access: say it once, in every section, instead of drawing empty charts.
      const msg = document.querySelector('#summary .state');
      for (const id of ['quality', 'first-failure', 'detection', 'subsets', 'next', 'tests', 'model']) {
        boxState(id, id + '-chart', (box) => Q.clear(box).append(msg.cloneNode(true)));
      }
      return;
    }
    await Promise.all([series(), detection(), QSubsets.show(base), nextOrder(), tests(), model()]);
    document.body.setAttribute('data-loaded', 'true');
  })();
})();
