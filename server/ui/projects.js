// Projects page: one row per project from GET /api/v1/overview, with a small APFDc trend per project.
'use strict';
(async () => {
  const box = document.getElementById('projects');
  Q.chartDefaults();
  Q.loading(box, 'projects');
  let data;
  try {
    data = await Q.api('/api/v1/overview');
  } catch (e) {
    Q.error(box, e);
    return;
  }
  if (!data.projects.length) {
    Q.empty(box, 'No projects yet: post a cycle with ', Q.code('qprio record --server URL --project NAME --cycle ID junit.xml'),
            ' or POST it to ', Q.code('/api/v1/projects/{project}/cycles'), '.');
    document.body.setAttribute('data-loaded', 'true');
    return;
  }
  const { el } = Q;
  const head = el('tr', {}, el('th', { scope: 'col' }, 'Project'), el('th', { class: 'num', scope: 'col' }, 'Cycles'),
                  el('th', { class: 'num', scope: 'col' }, 'Tests'), el('th', { class: 'num', scope: 'col' }, 'Failures'),
                  el('th', { scope: 'col' }, 'Last cycle'), el('th', { class: 'num', scope: 'col' }, 'APFDc qprio'),
                  el('th', { class: 'num', scope: 'col' }, 'APFDc baseline'), el('th', { class: 'num', scope: 'col' }, 'Δ'),
                  el('th', { scope: 'col' }, 'APFDc trend'));
  const body = el('tbody');
  const sparks = [];
  for (const p of data.projects) {
    const diff = p.mean_apfdc !== null && p.mean_baseline_apfdc !== null ? p.mean_apfdc - p.mean_baseline_apfdc : null;
    const canvas = el('canvas', { class: 'spark', width: 160, height: 32, 'aria-label': 'APFDc trend of ' + p.project });
    const trendCell = p.failing_cycles ? el('td', {}, el('div', { style: null }, canvas)) : el('td', { class: 'hint' }, 'no failing cycle yet');
    if (p.failing_cycles) sparks.push([canvas, p.apfdc_trend]);
    body.append(el('tr', {},
      el('td', { class: 'name' }, el('a', { href: '/ui/projects/' + encodeURIComponent(p.project) }, p.project)),
      el('td', { class: 'num' }, Q.fmtInt(p.cycles)), el('td', { class: 'num' }, Q.fmtInt(p.tests)),
      el('td', { class: 'num' }, Q.fmtInt(p.failures)),
      el('td', {}, p.last_cycle === null ? '–' : p.last_cycle, el('br'), el('span', { class: 'hint' }, Q.fmtAgo(p.last_cycle_at))),
      el('td', { class: 'num' }, Q.fmt3(p.mean_apfdc)), el('td', { class: 'num' }, Q.fmt3(p.mean_baseline_apfdc)),
      el('td', { class: 'num ' + (diff === null ? '' : diff >= 0 ? 'better' : 'worse') },
         diff === null ? '–' : (diff >= 0 ? '+' : '') + diff.toFixed(3)),
      trendCell));
  }
  Q.clear(box).append(el('div', { class: 'table-wrap' }, el('table', {}, el('thead', {}, head), body)));
  for (const [canvas, trend] of sparks) {
    new Chart(canvas, {
      type: 'line',
      data: { labels: trend.map((_, i) => i + 1),
              datasets: [{ data: trend, borderColor: Q.color('qprio'), borderWidth: 1.5, pointRadius: 0, spanGaps: true }] },
      options: { responsive: false, plugins: { legend: { display: false }, tooltip: { enabled: false } },
                 scales: { x: { display: false }, y: { display: false, min: 0, max: 1 } } },
    });
  }
  document.body.setAttribute('data-loaded', 'true');
})();
