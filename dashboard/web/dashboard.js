// cdlab dashboard: plain JavaScript, no build step. Reads the server-sent events of
// `cdlab dashboard` ("fast": profile, input, sample; "slow": trend, map, designs, events) and
// draws them with Chart.js (global `Chart`, Debian's libjs-chart.js). Every text from the run
// goes in with textContent, never as HTML.
'use strict';

(function () {
  const params = new URLSearchParams(window.location.search);
  // A dashboard beyond loopback prints its URL with ?token=...: every data request carries it.
  const token = params.get('token') || '';
  const withToken = (path) => (token ? path + '?token=' + encodeURIComponent(token) : path);

  const $ = (id) => document.getElementById(id);
  const setText = (id, text) => { $(id).textContent = text; };
  const num = (v, digits = 4) => (v === null || v === undefined ? '-' : Number(v).toPrecision(digits));

  let updates = 0;
  let latestK = null;
  let controllersShown = '';

  // Charts: no animation (10 updates a second), fixed y range per update from the data.
  const lineChart = (id, datasets, xTitle) => new Chart($(id), {
    type: 'line',
    data: { labels: [], datasets },
    options: {
      animation: false,
      responsive: true,
      maintainAspectRatio: false,
      normalized: true,
      elements: { point: { radius: 0 }, line: { borderWidth: 1.5 } },
      scales: { x: { title: { display: true, text: xTitle }, ticks: { maxTicksLimit: 10 } } },
      plugins: { legend: { labels: { boxWidth: 12 } } },
    },
  });
  const series = (label, color, dash) => ({
    label, data: [], borderColor: color, backgroundColor: color, borderDash: dash || [],
    fill: false, stepped: false,
  });

  const profileChart = lineChart('profile-chart', [
    series('measured y', '#457b9d'),
    series('noise-free y', '#e63946'),
  ], 'position (bin)');
  const actuatorChart = lineChart('actuator-chart', [
    series('applied u', '#2a9d8f'),
    series('u_max', '#999', [6, 4]),
    series('u_min', '#999', [6, 4]),
  ], 'actuator (bin)');
  const bendingChart = lineChart('bending-chart', [
    series('bending u[i-1] - 2u[i] + u[i+1] (worst per bin)', '#f4a261'),
    series('+limit', '#999', [6, 4]),
    series('-limit', '#999', [6, 4]),
  ], 'bending row (bin)');
  const trendChart = lineChart('trend-chart', [
    series('sigma (measured)', '#457b9d'),
    series('2-sigma (measured)', '#1d3557', [4, 2]),
    series('sigma (noise-free)', '#e63946'),
  ], 'sample');

  const indices = (n) => Array.from({ length: n }, (_, i) => i);
  const constant = (n, v) => Array.from({ length: n }, () => v);

  function onFast(s) {
    updates += 1;
    setText('updates', String(updates));
    setText('run', s.run_id || '-');
    setText('scenario', s.scenario || '-');
    setText('arm', s.arm || '-');
    latestK = s.k;
    setText('k', s.k === null ? '-' : String(s.k) + ' (t = ' + num(s.t) + ')');
    setText('controller', s.controller || '-');
    setText('orchestrator', s.orchestrator.state || '-');
    // The plant's word, and why it held or refused the latest command, if it did.
    setText('plant', s.paused ? 'paused (Resume goes on)' :
            (s.plant_state || '-') + (s.applied.reason ? ': ' + s.applied.reason : ''));
    const p = s.profile;
    setText('sigma', num(p.sigma) + ' / ' + num(p.two_sigma));
    setText('profile-n', p.n + ' points' + (p.y.length < p.n ? ', ' + p.y.length + ' bins (mean)' : ''));
    profileChart.data.labels = indices(p.y.length);
    profileChart.data.datasets[0].data = p.y;
    profileChart.data.datasets[1].data = p.y_clean;
    profileChart.update('none');

    const a = s.actuators;
    const lim = a.limits;
    const nu = a.u.length;
    actuatorChart.data.labels = indices(nu);
    actuatorChart.data.datasets[0].data = a.u;
    actuatorChart.data.datasets[1].data = lim ? constant(nu, lim.u_max) : [];
    actuatorChart.data.datasets[2].data = lim ? constant(nu, lim.u_min) : [];
    actuatorChart.update('none');
    setText('limits', lim ? lim.name + ': ' + lim.u_min + ' <= u <= ' + lim.u_max : 'limits not known yet');
    const nb = a.bending.length;
    bendingChart.data.labels = indices(nb);
    bendingChart.data.datasets[0].data = a.bending;
    bendingChart.data.datasets[1].data = lim ? constant(nb, lim.bend_limit) : [];
    bendingChart.data.datasets[2].data = lim ? constant(nb, -lim.bend_limit) : [];
    bendingChart.update('none');
    setText('bend-limit', lim ? '|bending| <= ' + lim.bend_limit + (lim.periodic ? ' (circular)' : ' (flat)') : '');
  }

  // Time x position map on a plain canvas: one row per kept sample (newest at the bottom),
  // a diverging scale symmetric about 0 (blue below target, red above).
  function drawMap(m) {
    const canvas = $('map');
    const rows = m.rows;
    const ctx = canvas.getContext('2d');
    if (!rows.length) { ctx.clearRect(0, 0, canvas.width, canvas.height); return; }
    const cols = rows[0].length;
    let max = 0;
    for (const r of rows) for (const v of r) if (v !== null) max = Math.max(max, Math.abs(v));
    if (max === 0) max = 1;
    canvas.width = cols;
    canvas.height = rows.length;
    const img = ctx.createImageData(cols, rows.length);
    rows.forEach((r, i) => r.forEach((v, j) => {
      const o = 4 * (i * cols + j);
      const x = v === null ? 0 : Math.max(-1, Math.min(1, v / max));
      const w = Math.round(255 * (1 - Math.abs(x)));
      img.data[o] = x > 0 ? 255 : w;
      img.data[o + 1] = w;
      img.data[o + 2] = x < 0 ? 255 : w;
      img.data[o + 3] = v === null ? 64 : 255;
    }));
    ctx.putImageData(img, 0, 0);
    setText('map-note', rows.length + ' samples (at most one per ' + m.stride + '), ' + cols + ' bins');
    setText('map-scale', 'blue -' + num(max, 3) + ', white 0, red +' + num(max, 3) +
            '; samples ' + m.k[0] + ' to ' + m.k[m.k.length - 1] + ' (top to bottom)');
  }

  function showDesigns(designs) {
    const box = $('designs');
    box.replaceChildren();
    for (const [id, d] of Object.entries(designs)) {
      const h = document.createElement('h3');
      h.textContent = id + ' (' + d.kind + ', model ' + d.model + ' v' + d.model_version +
                      (d.arm ? ', ' + d.arm : '') + ')';
      const table = document.createElement('table');
      for (const f of d.facts) {
        const tr = table.insertRow();
        tr.insertCell().textContent = f.name;
        const vals = f.values.map((v) => num(v)).join(', ') +
                     (f.values_total > f.values.length ? ', ... (' + f.values_total + ')' : '');
        tr.insertCell().textContent = [vals, f.text].filter((x) => x).join(' ');
        tr.insertCell().textContent = f.unit;
      }
      box.append(h, table);
    }
    if (!box.childElementCount) box.textContent = 'no design yet';
  }

  function showEvents(events) {
    const list = $('events');
    list.replaceChildren();
    for (let i = events.length - 1; i >= 0; i -= 1) {
      const e = events[i];
      const li = document.createElement('li');
      const kind = document.createElement('span');
      kind.className = 'kind ' + (/^[a-z-]+$/.test(e.kind) ? e.kind : '');
      kind.textContent = e.kind;
      li.append(kind, document.createTextNode(' [' + e.k + '] ' + e.detail));
      list.append(li);
    }
  }

  function onSlow(s) {
    const t = s.trend;
    trendChart.data.labels = t.k;
    trendChart.data.datasets[0].data = t.sigma;
    trendChart.data.datasets[1].data = t.two_sigma;
    trendChart.data.datasets[2].data = t.sigma_clean;
    trendChart.update('none');
    drawMap(s.map);
    showDesigns(s.designs);
    showEvents(s.events);
    const names = s.controllers.join('\u0000');
    if (names !== controllersShown) {
      controllersShown = names;
      const sel = $('swap-controller');
      sel.replaceChildren();
      for (const c of s.controllers) {
        const o = document.createElement('option');
        o.value = c;
        o.textContent = c;
        sel.append(o);
      }
    }
  }

  function connect() {
    const es = new EventSource(withToken('/events'));
    es.addEventListener('open', () => {
      setText('connection', 'live');
      $('connection').className = 'ok';
    });
    es.addEventListener('error', () => {
      setText('connection', 'disconnected; retrying');
      $('connection').className = 'warn';
    });
    es.addEventListener('fast', (ev) => onFast(JSON.parse(ev.data)));
    es.addEventListener('slow', (ev) => onSlow(JSON.parse(ev.data)));
  }

  async function post(path, body) {
    const headers = { 'Content-Type': 'application/json' };
    if (token) headers.Authorization = 'Bearer ' + token;
    const out = $('request-result');
    out.className = 'note';
    out.textContent = 'asking...';
    try {
      const res = await fetch(path, { method: 'POST', headers, body: JSON.stringify(body || {}) });
      const answer = await res.json();
      if (res.ok) {
        out.className = 'ok';
        out.textContent = 'accepted: ' + (answer.detail || '');
      } else {
        out.className = 'refused';
        out.textContent = 'refused (' + res.status + '): ' + (answer.error || '');
      }
    } catch (e) {
      out.className = 'refused';
      out.textContent = 'request failed: ' + e;
    }
  }

  $('swap-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const body = { controller: $('swap-controller').value };
    const k = $('swap-sample').value;
    if (k !== '') body.at_sample = Number(k);
    post('/swap', body);
  });
  $('pause-button').addEventListener('click', () => post('/pause'));
  $('resume-button').addEventListener('click', () => post('/resume'));
  // A sensible default sample: 50 ahead of the plant, once the first sample is known.
  $('swap-sample').addEventListener('focus', () => {
    if ($('swap-sample').value === '' && latestK !== null) $('swap-sample').value = String(latestK + 50);
  });

  connect();
}());
