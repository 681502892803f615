// Project page, observation report: GET /api/v1/projects/{p}/subsets drawn as a chart (share of expected test
// time against the share of failing cycles and of failures caught, the confidence targets marked at their
// shares) and a small table. Only reads the API; every figure is the daemon's. Used by project.js.
'use strict';
const QSubsets = (() => {
  const { el } = Q;
  // The chart's curve; the table shows the shares a team usually picks from, and the targets.
  const CURVE = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1];
  const TABLE = [0.1, 0.2, 0.3, 0.5];
  const CYCLES = 50;
  let chart = null;

  const pct = (x) => (x === null || x === undefined ? '–' : Math.round(100 * x) + '%');
  const same = (a, b) => Math.abs(a - b) < 1e-9;

  function median(r) {
    if (r.median_first_failure_seconds === null || r.median_first_failure_seconds === undefined) {
      return r.failing_cycles_caught === null || r.failing_cycles_caught === undefined ? '–' : 'more than half missed';
    }
    return Q.fmtSeconds(r.median_first_failure_seconds);
  }
  function saved(r) {
    if (r.time_saved === null || r.time_saved === undefined) return '–';
    const s = r.seconds_saved;
    return Q.fmtPct(r.time_saved) + (s === null || s === undefined ? '' : ' (' + Q.fmtSeconds(s) + ' a cycle)');
  }

  function table(box, answer) {
    const head = el('tr', {}, el('th', { scope: 'col' }, 'Share or target'), el('th', { class: 'num', scope: 'col' }, 'Failing cycles caught'),
                    el('th', { class: 'num', scope: 'col' }, 'Failures caught'), el('th', { class: 'num', scope: 'col' }, 'Median time to first failure'),
                    el('th', { class: 'num', scope: 'col' }, 'Time saved'));
    const body = el('tbody', { id: 'subsets-body' });
    const row = (label, r) => body.append(el('tr', {}, el('td', {}, label), el('td', { class: 'num' }, Q.fmtPct(r.failing_cycles_caught)),
      el('td', { class: 'num' }, Q.fmtPct(r.failures_caught)), el('td', { class: 'num' }, median(r)), el('td', { class: 'num' }, saved(r))));
    for (const r of answer.shares.filter((s) => TABLE.some((t) => same(t, s.share)))) row(pct(r.share) + ' of the time', r);
    for (const c of answer.confidence) {
      if (c.share === null || c.share === undefined) {
        body.append(el('tr', {}, el('td', {}, pct(c.confidence) + ' target'),
                       el('td', { colspan: 4, class: 'hint' }, c.reason || answer.reason || 'no share reaches it')));
      } else {
        row(pct(c.confidence) + ' target: ' + Q.fmtPct(c.share) + ' of the time', c);
      }
    }
    Q.clear(box).append(el('div', { class: 'table-wrap' }, el('table', {}, el('thead', {}, head), body)));
  }

  function draw(box, answer) {
    Q.clear(box).append(el('canvas', { id: 'subsets-chart' }));
    const shares = answer.shares.slice().sort((a, b) => a.share - b.share);
    const targets = answer.confidence.filter((c) => c.share !== null && c.share !== undefined);
    const line = (key) => shares.map((r) => ({ x: r.share, y: r[key] }));
    const axis = (text) => ({ min: 0, max: 1, title: { display: true, text }, ticks: { callback: (v) => Math.round(v * 100) + '%' } });
    chart = new Chart(document.getElementById('subsets-chart'), {
      type: 'line',
      data: { datasets: [
        { label: 'failing cycles caught', data: line('failing_cycles_caught'), pointRadius: 2.5, borderWidth: 2, borderColor: Q.color('qprio'), backgroundColor: Q.color('qprio') },
        { label: 'failures caught', data: line('failures_caught'), pointRadius: 2.5, borderWidth: 2, borderDash: [6, 4], borderColor: Q.color('baseline'), backgroundColor: Q.color('baseline') },
        { label: 'confidence targets', kind: 'targets', data: targets.map((c) => ({ x: c.share, y: c.failing_cycles_caught, target: c.confidence })),
          showLine: false, pointStyle: 'triangle', pointRadius: 7, borderColor: Q.color('optimal'), backgroundColor: Q.color('optimal') },
      ] },
      options: {
        parsing: false, interaction: { mode: 'nearest', intersect: false },
        scales: { x: { type: 'linear', ...axis('share of expected test time run') }, y: axis('caught') },
        plugins: { tooltip: { callbacks: {
          title: (items) => (items.length ? Q.fmtPct(items[0].parsed.x) + ' of the time' : ''),
          label: (c) => (c.dataset.kind === 'targets' ? pct(c.raw.target) + ' target: ' + Q.fmtPct(c.parsed.y) + ' of failing cycles caught'
                                                      : c.dataset.label + ': ' + Q.fmtPct(c.parsed.y)),
        } } },
      },
    });
  }

  // Fills #subsets, #subsets-table and #subsets-note from the project's report.
  async function show(base) {
    const box = document.getElementById('subsets'), tbox = document.getElementById('subsets-table');
    const note = document.getElementById('subsets-note');
    if (chart) { chart.destroy(); chart = null; }
    note.textContent = '';
    Q.loading(box, 'the subset report');
    Q.clear(tbox);
    let answer;
    try {
      answer = await Q.api(base + '/subsets?shares=' + CURVE.join(',') + '&cycles=' + CYCLES);
    } catch (e) {
      Q.error(box, e);
      return;
    }
    if (!answer.cycles) {
      Q.empty(box, 'No failing cycles evaluated yet: the report replays the failing cycles qprio has scored.');
      return;
    }
    note.textContent = 'Failing cycles replayed: ' + Q.fmtInt(answer.cycles) + (answer.cycles < answer.requested_cycles
      ? ' (all there are so far; up to ' + Q.fmtInt(answer.requested_cycles) + ' are used).' : ', the newest.');
    draw(box, answer);
    table(tbox, answer);
  }

  return { show };
})();
