// Taxi page: runs the benchmark with the form's hyperparameters through GET /api/v1/benchmarks/taxi and draws
// its learning curve (mean steps and return per block of episodes) against the optimum, plus the evaluation.
'use strict';
(() => {
  const { el } = Q;
  Q.chartDefaults();
  const form = document.getElementById('params');
  const button = document.getElementById('run');
  const cards = document.getElementById('result-cards');
  const curveBox = document.getElementById('curve');
  let chart = null;

  Q.empty(curveBox, 'Press ', el('strong', {}, 'Run benchmark'), ' to train an agent with these hyperparameters.');

  function card(label, value, sub) {
    return el('div', { class: 'card' }, el('div', { class: 'label' }, label), el('div', { class: 'value' }, value),
              sub ? el('div', { class: 'sub' }, sub) : null);
  }

  async function run(ev) {
    if (ev) ev.preventDefault();
    const query = new URLSearchParams(new FormData(form)).toString();
    button.disabled = true;
    if (chart) { chart.destroy(); chart = null; }
    Q.loading(curveBox, 'the benchmark (training ' + form.elements.episodes.value + ' episodes)');
    Q.clear(cards);
    let r;
    try {
      r = await Q.api('/api/v1/benchmarks/taxi?' + query);
    } catch (e) {
      Q.error(curveBox, e);
      button.disabled = false;
      return;
    }
    button.disabled = false;
    cards.append(
      card('Greedy mean steps', Q.fmt3(r.mean_steps), 'optimum ' + Q.fmt3(r.optimal_mean_steps) + ' over the 300 starts'),
      card('Optimal starts', Q.fmtPct(r.optimal_fraction), 'greedy episode as short as the solver\'s'),
      card('Success rate', Q.fmtPct(r.success_rate), 'mean return ' + Q.fmt3(r.mean_return)),
      card('Random-start evaluation', Q.fmt3(r.eval_mean_steps) + ' steps',
           Q.fmtPct(r.eval_success_rate) + ' solved of ' + Q.fmtInt(r.eval_episodes) + ' episodes'),
      card('Training', Q.fmtSeconds(r.train_seconds), Q.fmtInt(r.train_steps) + ' steps, ' + Q.fmtInt(Math.round(r.train_steps_per_second)) + ' steps/s'));
    const curve = r.learning_curve;
    Q.clear(curveBox).append(el('canvas', { id: 'curve-chart' }));
    const xs = curve.map((p) => p.episode);
    chart = new Chart(document.getElementById('curve-chart'), {
      type: 'line',
      data: { datasets: [
        { label: 'mean steps per episode', data: curve.map((p) => ({ x: p.episode, y: p.mean_steps })), yAxisID: 'steps', pointRadius: 0, borderWidth: 2, borderColor: Q.color('qprio') },
        { label: 'optimum (' + r.optimal_mean_steps.toFixed(2) + ' steps)', data: [{ x: xs[0], y: r.optimal_mean_steps }, { x: xs[xs.length - 1], y: r.optimal_mean_steps }], yAxisID: 'steps', pointRadius: 0, borderWidth: 1.5, borderDash: [6, 4], borderColor: Q.color('optimal') },
        { label: 'mean return per episode', data: curve.map((p) => ({ x: p.episode, y: p.mean_return })), yAxisID: 'ret', pointRadius: 0, borderWidth: 1.5, borderColor: Q.color('baseline') },
      ] },
      options: {
        parsing: false, interaction: { mode: 'index', intersect: false },
        scales: { x: { type: 'linear', title: { display: true, text: 'training episode' }, ticks: { precision: 0 } },
                  steps: { type: 'linear', position: 'left', min: 0, title: { display: true, text: 'steps' } },
                  ret: { type: 'linear', position: 'right', title: { display: true, text: 'return' }, grid: { drawOnChartArea: false } } },
        plugins: { tooltip: { callbacks: { label: (c) => c.dataset.label + ': ' + Q.fmt3(c.parsed.y) } } },
      },
    });
    document.body.setAttribute('data-loaded', 'true');
  }

  form.addEventListener('submit', run);
  // The defaults run once on load, so the page shows a curve straight away (about 0.1 s with the defaults).
  if (new URLSearchParams(location.search).get('run') !== '0') run();
})();
