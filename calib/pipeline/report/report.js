// The report's interactive plots (docs/report.md), drawn with Chart.js from the data rigcal-run
// writes into the page as JSON (the script element of id rigcal-data, report_data.h). Every plot
// container (a div of class plot, data-plot the ids of its specs) holds the plot's PNG; the plots
// of its specs replace the PNG once they are drawn, and where one cannot be, the PNG stays and the
// error is kept. The page states how it went on its body element: data-plots (containers),
// data-plots-drawn, data-errors, data-report="done"; with "?check" in the address also each
// container's data-ink, its canvases' coloured pixels, and data-worst-hover, the hover text of the
// worst view's worst corner (tests/calib/pipeline/report_browser_test.cc reads them).
'use strict';

(function () {
  const errors = [];
  function noteError(message) {
    errors.push(message);
    if (document.body) document.body.dataset.errors = errors.join(' | ');
  }
  window.addEventListener('error', (e) => noteError(e.message || String(e.error || 'error')));
  window.addEventListener('unhandledrejection', (e) => noteError(String(e.reason)));

  const BLUE = 'rgb(30,110,200)';
  const RED = 'rgb(210,40,40)';
  const GREEN = 'rgb(40,140,40)';
  const GREY = 'rgb(150,150,150)';
  const COLOURS = [BLUE, RED, GREEN];
  const VIRIDIS = ['#440154', '#472d7b', '#3b528b', '#2c728e', '#21918c', '#28ae80', '#5ec962', '#addc30',
    '#fde725'];

  function fixed(x, decimals) {
    return x === null || x === undefined ? 'none' : Number(x).toFixed(decimals);
  }

  function clamp(x, lo, hi) {
    return Math.min(hi, Math.max(lo, x));
  }

  // Viridis at t in [0, 1], linear between its nine stops.
  function viridis(t) {
    const f = clamp(t, 0, 1) * (VIRIDIS.length - 1);
    const k = Math.min(Math.floor(f), VIRIDIS.length - 2);
    const mix = (a, b) => Math.round(a + (b - a) * (f - k));
    const rgb = (hex) => [1, 3, 5].map((i) => parseInt(hex.substr(i, 2), 16));
    const a = rgb(VIRIDIS[k]), b = rgb(VIRIDIS[k + 1]);
    return `rgb(${mix(a[0], b[0])},${mix(a[1], b[1])},${mix(a[2], b[2])})`;
  }

  function title(text) {
    return {display: true, text: text, font: {size: 13}};
  }

  function axis(label, extra) {
    return Object.assign({type: 'linear', title: {display: label !== '', text: label}}, extra);
  }

  // The options every plot shares: no animation (a report is read, not watched), the container's
  // size, the title, hover text from `label`.
  function options(spec, scales, label, extra) {
    return Object.assign({
      animation: false,
      responsive: true,
      maintainAspectRatio: false,
      interaction: {mode: 'nearest', intersect: true},
      scales: scales,
      plugins: {
        title: title(spec.title),
        legend: {display: true, labels: {boxWidth: 12}},
        tooltip: {callbacks: {label: label}, filter: (item) => item.raw && item.raw.i !== undefined},
      },
    }, extra);
  }

  // Pads a chart so that its plot area is square: equal scales on both axes then draw a circle round.
  function squareArea(chart) {
    const a = chart.chartArea, w = a.right - a.left, h = a.bottom - a.top;
    const d = Math.abs(w - h) / 2;
    chart.options.layout.padding = w > h ? {left: d, right: d} : {top: d, bottom: d};
    chart.update('none');
    return chart;
  }

  // A line of the residual plots' hover text, and the image to open on a click.
  function observationText(data, camera, i, stage) {
    const o = data.observations[camera];
    const before = stage === 'before';
    const du = before ? o.before_du[i] : o.du[i], dv = before ? o.before_dv[i] : o.dv[i];
    const lines = [
      `set ${o.set[i]}, ${data.cameras[camera].name}, corner ${o.corner[i]}` +
        (o.outliers.includes(i) ? ' (outlier, removed)' : ''),
      `residual ${before ? 'before' : 'after'} (${fixed(du, 4)}, ${fixed(dv, 4)}) px, ` +
        `|r| ${fixed(Math.hypot(du, dv), 4)} px`,
      `at pixel (${fixed(o.u[i], 1)}, ${fixed(o.v[i], 1)})`,
    ];
    if (imageOf(data, o.set[i], camera)) lines.push('click: open the image');
    return lines;
  }

  // The link to the image of camera's view of set, if the page has one.
  let imageIndex = null;
  function imageOf(data, set, camera) {
    if (!imageIndex) {
      imageIndex = new Map();
      for (const v of data.views) if (v.image) imageIndex.set(`${v.set}/${v.camera}`, v.image);
    }
    return imageIndex.get(`${set}/${camera}`);
  }

  // Opens the image of the clicked observation.
  function openImage(data, camera) {
    return (event, elements, chart) => {
      if (elements.length === 0) return;
      const raw = chart.data.datasets[elements[0].datasetIndex].data[elements[0].index];
      if (raw.i === undefined) return;
      const image = imageOf(data, data.observations[camera].set[raw.i], camera);
      if (image) window.open(image, '_blank');
    };
  }

  // A residual cloud, as plot_residual_scatter draws it: the corners kept (points beyond the
  // limit drawn at its edge), the outliers removed, and the circle of the kept corners' RMS.
  function residuals(canvas, spec, data) {
    const o = data.observations[spec.camera];
    const before = spec.stage === 'before';
    const du = before ? o.before_du : o.du, dv = before ? o.before_dv : o.dv;
    const lim = spec.limit;
    const outlier = new Set(o.outliers);
    const kept = [], removed = [];
    let sum2 = 0;
    for (let i = 0; i < du.length; ++i) {
      const p = {x: clamp(du[i], -lim, lim), y: clamp(dv[i], -lim, lim), i: i};
      if (outlier.has(i)) {
        removed.push(p);
      } else {
        kept.push(p);
        sum2 += du[i] * du[i] + dv[i] * dv[i];
      }
    }
    const rms = kept.length ? Math.sqrt(sum2 / kept.length) : 0;
    const circle = [];
    for (let k = 0; k <= 72; ++k) {
      circle.push({x: rms * Math.cos(k * Math.PI / 36), y: rms * Math.sin(k * Math.PI / 36)});
    }
    const scale = {min: -lim, max: lim};
    // Chart.js draws the dataset of the lowest order last, on top: the circle over the cloud.
    const datasets = [
      {label: `RMS ${fixed(rms, 4)} px`, data: circle, showLine: true, pointRadius: 0, borderColor: RED,
        borderWidth: 1.5, order: 0},
      {label: `corners (N=${kept.length})`, data: kept, pointRadius: 2, pointHoverRadius: 5,
        backgroundColor: BLUE, borderColor: BLUE, order: 2},
    ];
    if (removed.length > 0) {
      datasets.push({label: `outliers removed (${removed.length})`, data: removed, pointStyle: 'crossRot',
        pointRadius: 5, borderColor: RED, backgroundColor: RED, order: 1});
    }
    return squareArea(new Chart(canvas, {
      type: 'scatter',
      data: {datasets: datasets},
      options: options(spec,
        {x: axis('du [px]', scale), y: axis('dv [px]', Object.assign({reverse: true}, scale))},
        (ctx) => observationText(data, spec.camera, ctx.raw.i, spec.stage),
        {onClick: openImage(data, spec.camera)}),
    }));
  }

  // The histogram of the kept corners' residual norms after the solve over [0, limit].
  function histogram(canvas, spec, data) {
    const o = data.observations[spec.camera];
    const outlier = new Set(o.outliers);
    const counts = new Array(spec.bins).fill(0);
    for (let i = 0; i < o.du.length; ++i) {
      if (outlier.has(i)) continue;
      const b = clamp(Math.floor(Math.hypot(o.du[i], o.dv[i]) / spec.limit * spec.bins), 0, spec.bins - 1);
      ++counts[b];
    }
    const width = spec.limit / spec.bins;
    const bars = counts.map((n, b) => ({x: (b + 0.5) * width, y: n, i: b}));
    const settings = options(spec, {x: axis('|residual| [px]', {min: 0, max: spec.limit, offset: false}),
      y: axis('count', {beginAtZero: true})},
    (ctx) => `${fixed(ctx.raw.i * width, 4)} to ${fixed((ctx.raw.i + 1) * width, 4)} px: ${ctx.raw.y} corners`,
    {interaction: {mode: 'nearest', intersect: false, axis: 'x'}});
    settings.plugins.legend.display = false;
    return new Chart(canvas, {
      type: 'bar',
      data: {datasets: [{label: 'corners', data: bars, backgroundColor: BLUE, barPercentage: 1,
        categoryPercentage: 1}]},
      options: settings,
    });
  }

  // The image's axes: u across, v down, the image's extent.
  function imageScales(camera) {
    return {
      x: axis('u [px]', {min: 0, max: camera.width}),
      y: axis('v [px]', {min: 0, max: camera.height, reverse: true}),
    };
  }

  // The residuals after the solve at their corners, magnified by spec.scale: a point per corner
  // (for its hover text) and a line from it along its residual.
  function vectors(canvas, spec, data) {
    const o = data.observations[spec.camera];
    const outlier = new Set(o.outliers);
    const points = [];
    for (let i = 0; i < o.u.length; ++i) if (!outlier.has(i)) points.push({x: o.u[i], y: o.v[i], i: i});
    const arrows = {
      id: 'arrows',
      afterDatasetsDraw(chart) {
        const {ctx, chartArea: area, scales: {x, y}} = chart;
        ctx.save();
        ctx.beginPath();
        ctx.rect(area.left, area.top, area.right - area.left, area.bottom - area.top);
        ctx.clip();
        ctx.strokeStyle = BLUE;
        ctx.lineWidth = 1;
        ctx.beginPath();
        for (const p of points) {
          ctx.moveTo(x.getPixelForValue(p.x), y.getPixelForValue(p.y));
          ctx.lineTo(x.getPixelForValue(p.x + spec.scale * o.du[p.i]),
            y.getPixelForValue(p.y + spec.scale * o.dv[p.i]));
        }
        ctx.stroke();
        ctx.restore();
      },
    };
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: [{label: `corners (N=${points.length})`, data: points, pointRadius: 1, pointHoverRadius: 5,
        backgroundColor: BLUE, borderColor: BLUE}]},
      options: options(spec, imageScales(data.cameras[spec.camera]),
        (ctx) => observationText(data, spec.camera, ctx.raw.i, 'after'),
        {onClick: openImage(data, spec.camera)}),
      plugins: [arrows],
    });
  }

  // A heat map (plot_heatmap, plot_coverage): cells coloured viridis from 0 to the largest value,
  // white where there is nothing; hovering a cell states its extent and value.
  function heatmap(canvas, spec) {
    const rows = spec.values.length, cols = rows ? spec.values[0].length : 0;
    let peak = 0;
    for (const row of spec.values) for (const v of row) if (v !== null) peak = Math.max(peak, v);
    const blank = (v) => v === null || (spec.blank_zero && v === 0);
    const cellX = (c) => spec.x0 + (spec.x1 - spec.x0) * c / cols;
    const cellY = (r) => spec.y0 + (spec.y1 - spec.y0) * r / rows;
    const centres = [];
    for (let r = 0; r < rows; ++r) {
      for (let c = 0; c < cols; ++c) {
        const centre = {x: (cellX(c) + cellX(c + 1)) / 2, y: (cellY(r) + cellY(r + 1)) / 2};
        centres.push(Object.assign(centre, {i: centres.length, r: r, c: c}));
      }
    }
    const cells = {
      id: 'cells',
      beforeDatasetsDraw(chart) {
        const {ctx, scales: {x, y}} = chart;
        ctx.save();
        for (const p of centres) {
          const v = spec.values[p.r][p.c];
          if (blank(v)) continue;
          ctx.fillStyle = viridis(peak > 0 ? v / peak : 0);
          const left = x.getPixelForValue(cellX(p.c)), right = x.getPixelForValue(cellX(p.c + 1));
          const top = y.getPixelForValue(cellY(p.r)), bottom = y.getPixelForValue(cellY(p.r + 1));
          ctx.fillRect(left, top, right - left + 0.5, bottom - top + (bottom > top ? 0.5 : -0.5));
        }
        ctx.restore();
      },
    };
    const range = (lo, hi) => `${fixed(lo, 1)} to ${fixed(hi, 1)}`;
    const text = (ctx) => {
      const p = ctx.raw, v = spec.values[p.r][p.c];
      return `${spec.x_label.split(' ')[0]} ${range(cellX(p.c), cellX(p.c + 1))}, ` +
        `${spec.y_label.split(' ')[0]} ${range(cellY(p.r), cellY(p.r + 1))}: ` +
        (blank(v) ? 'nothing' : `${spec.unit === 'corners' ? v : fixed(v, 4)} ${spec.unit}`);
    };
    const ys = {min: Math.min(spec.y0, spec.y1), max: Math.max(spec.y0, spec.y1), reverse: spec.y_down};
    const settings = options(spec,
      {x: axis(spec.x_label, {min: spec.x0, max: spec.x1}), y: axis(spec.y_label, ys)}, text,
      {interaction: {mode: 'nearest', intersect: false}});
    settings.plugins.legend.display = false;
    const top = spec.unit === 'corners' ? peak : fixed(peak, 4);
    settings.plugins.subtitle = {display: true,
      text: `dark purple 0 to yellow ${top} ${spec.unit}; white: ${spec.blank_zero ? 'none' : 'not seen'}`};
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: [{label: spec.unit, data: centres, pointRadius: 0, pointHitRadius: 6, pointHoverRadius: 3,
        backgroundColor: RED}]},
      options: settings,
      plugins: [cells],
    });
  }

  // Lines from y = 0 up (plot_lines): a measured series and its prediction share a colour, the
  // prediction dashed.
  function lines(canvas, spec) {
    const datasets = spec.series.map((l, s) => ({
      label: l.name + (l.dashed ? ' (dashed)' : ''),
      data: l.x.map((x, k) => ({x: x, y: l.y[k], i: k})),
      showLine: true,
      borderDash: l.dashed ? [6, 4] : [],
      borderColor: COLOURS[Math.floor(s / 2) % 3],
      backgroundColor: COLOURS[Math.floor(s / 2) % 3],
      pointRadius: 3,
    }));
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: datasets},
      options: options(spec, {x: axis(spec.x_label, {min: 0}), y: axis(spec.y_label, {beginAtZero: true})},
        (ctx) => `${ctx.dataset.label}: ${fixed(ctx.raw.y, 5)} at ${fixed(ctx.raw.x, 1)}`),
    });
  }

  // Ratios per label (plot_ratios): a dot per label and series, the band where they lie when all
  // is well shaded, a line at 1.
  function ratios(canvas, spec) {
    let top = Math.max(spec.band[1], 1);
    for (const s of spec.series) for (const v of s.values) if (v !== null) top = Math.max(top, v);
    const n = spec.series.length;
    const datasets = spec.series.map((s, k) => ({
      label: s.name,
      data: s.values.map((v, i) => (v === null ? null :
        {x: i + (n > 1 ? (k / (n - 1) - 0.5) * 0.3 : 0), y: Math.min(v, 1.15 * top), v: v, i: i}))
        .filter((p) => p !== null),
      pointRadius: 5,
      pointHoverRadius: 7,
      backgroundColor: COLOURS[k % 3],
      borderColor: COLOURS[k % 3],
    }));
    const band = {
      id: 'band',
      beforeDatasetsDraw(chart) {
        const {ctx, chartArea: area, scales: {y}} = chart;
        ctx.save();
        ctx.fillStyle = 'rgba(120,200,120,0.35)';
        const lo = y.getPixelForValue(spec.band[0]), hi = y.getPixelForValue(spec.band[1]);
        ctx.fillRect(area.left, hi, area.right - area.left, lo - hi);
        ctx.strokeStyle = 'rgb(40,40,40)';
        ctx.beginPath();
        ctx.moveTo(area.left, y.getPixelForValue(1));
        ctx.lineTo(area.right, y.getPixelForValue(1));
        ctx.stroke();
        ctx.restore();
      },
    };
    const labels = spec.labels;
    return new Chart(canvas, {
      type: 'scatter',
      data: {datasets: datasets},
      options: options(spec, {
        x: axis('', {min: -0.5, max: labels.length - 0.5,
          ticks: {stepSize: 1, callback: (v) => Number.isInteger(v) && labels[v] !== undefined ? labels[v] : ''}}),
        y: axis(spec.y_label, {min: 0, max: 1.15 * top}),
      }, (ctx) => `${labels[ctx.raw.i]}: ${ctx.dataset.label} ${fixed(ctx.raw.v, 3)}`),
      plugins: [band],
    });
  }

  // The rig in the master frame, turned by dragging: cameras (blue front, green back) with their
  // optical axes and names, the board's outline in every global set, the master's axes. Drawn
  // as an orthographic projection onto a 2D chart (no WebGL): azimuth turns about the master's
  // y axis, elevation tilts toward looking along it (90: from above, as rig_above.png; 0: from the
  // side, as rig_side.png).
  function rig(canvas, spec, data, box) {
    const points = [];
    for (const c of data.cameras) points.push(c.centre);
    for (const s of data.sets) for (const p of s.outline) points.push(p);
    const centre = [0, 1, 2].map((k) => points.reduce((sum, p) => sum + p[k], 0) / Math.max(points.length, 1));
    const radius = Math.max(1,
      ...points.map((p) => Math.hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2])));
    const view = {azimuth: 0, elevation: 90};
    const project = (p) => {
      const a = view.azimuth * Math.PI / 180, e = view.elevation * Math.PI / 180;
      const x = p[0] - centre[0], y = p[1] - centre[1], z = p[2] - centre[2];
      const zr = Math.sin(a) * x + Math.cos(a) * z;
      return {x: Math.cos(a) * x - Math.sin(a) * z, y: -Math.cos(e) * y + Math.sin(e) * zr};
    };
    const along = (p, axis, length) => [0, 1, 2].map((k) => p[k] + axis[k] * length);
    // Each dataset's points in 3D, projected anew at every turn.
    const shapes = [];
    const labels = [];
    for (const s of data.sets) {
      shapes.push({label: `set ${s.id}`, points: s.outline.concat([s.outline[0]]), colour: GREY, width: 1,
        radius: 2,
        text: [`set ${s.id}: board outline`, `RMS ${fixed(s.rms, 4)} px, ${s.count} corners`]});
    }
    data.cameras.forEach((c) => {
      const colour = c.side === 'front' ? BLUE : GREEN;
      shapes.push({label: c.name, points: [c.centre, along(c.centre, c.axes[2], 0.3 * radius)], colour: colour,
        width: 2, radius: [5, 0],
        text: [`${c.name} (${c.side})`, `centre (${c.centre.map((v) => fixed(v, 1)).join(', ')}) mm`]});
      labels.push({p: c.centre, text: `${c.name} (${c.side})`, colour: colour});
    });
    const datasets = shapes.map((s, k) => ({
      label: s.label,
      data: s.points.map((p, j) => Object.assign(project(p), j === 0 && s.text ? {i: k} : {})),
      showLine: true,
      borderColor: s.colour,
      backgroundColor: s.colour,
      borderWidth: s.width,
      pointRadius: s.radius,
      pointHoverRadius: 7,
    }));
    // The cameras' names, and the master frame's axes in the corner, as the view turns them.
    const names = {
      id: 'names',
      afterDatasetsDraw(chart) {
        const {ctx, chartArea: area, scales: {x, y}} = chart;
        ctx.save();
        ctx.font = '12px sans-serif';
        ctx.textBaseline = 'bottom';
        const origin = project(centre), at = {x: area.left + 40, y: area.bottom - 40};
        ctx.strokeStyle = ctx.fillStyle = 'rgb(60,60,60)';
        ['x', 'y', 'z'].forEach((name, k) => {
          const q = project([0, 1, 2].map((j) => centre[j] + (j === k ? 1 : 0)));
          const dx = (q.x - origin.x) * 30, dy = -(q.y - origin.y) * 30;
          ctx.beginPath();
          ctx.moveTo(at.x, at.y);
          ctx.lineTo(at.x + dx, at.y + dy);
          ctx.stroke();
          ctx.fillText(name, at.x + dx * 1.2 - 3, at.y + dy * 1.2 + 6);
        });
        for (const l of labels) {
          const q = project(l.p);
          const px = x.getPixelForValue(q.x), py = y.getPixelForValue(q.y);
          const w = ctx.measureText(l.text).width;
          // Right of the point and above it, unless that leaves the plot.
          const left = px + 6 + w > area.right ? px - 6 - w : px + 6;
          const bottom = py - 6 - 12 < area.top ? py + 6 + 12 : py - 6;
          ctx.fillStyle = l.colour;
          ctx.fillText(l.text, Math.max(area.left, left), bottom);
        }
        ctx.fillStyle = 'rgb(60,60,60)';
        ctx.fillText('master frame', area.left + 10, area.bottom);
        ctx.restore();
      },
    };
    const chart = new Chart(canvas, {
      type: 'scatter',
      data: {datasets: datasets},
      options: options(spec, {x: {type: 'linear', display: false}, y: {type: 'linear', display: false}},
        (ctx) => shapes[ctx.raw.i].text, {
          plugins: {title: title(spec.title + '; blue: front cameras, green: back, grey: the board in each set'),
            legend: {display: false},
            tooltip: {callbacks: {label: (ctx) => shapes[ctx.raw.i].text},
              filter: (item) => item.raw.i !== undefined}},
        }),
      plugins: [names],
    });
    // The same mm per pixel across and up: the range fits the scene's sphere in the plot area.
    const redraw = () => {
      datasets.forEach((d, k) => shapes[k].points.forEach((p, j) => Object.assign(d.data[j], project(p))));
      const area = chart.chartArea;
      const aspect = (area.right - area.left) / Math.max(1, area.bottom - area.top);
      const r = 1.15 * radius;
      Object.assign(chart.options.scales.x, {min: -r * Math.max(aspect, 1), max: r * Math.max(aspect, 1)});
      Object.assign(chart.options.scales.y, {min: -r / Math.min(aspect, 1), max: r / Math.min(aspect, 1)});
      chart.update('none');
    };
    redraw();
    let drag = null;
    canvas.addEventListener('pointerdown', (e) => {
      drag = {x: e.clientX, y: e.clientY};
      canvas.setPointerCapture(e.pointerId);
    });
    canvas.addEventListener('pointermove', (e) => {
      if (!drag) return;
      view.azimuth += (e.clientX - drag.x) * 0.5;
      view.elevation = clamp(view.elevation + (e.clientY - drag.y) * 0.5, -90, 90);
      drag = {x: e.clientX, y: e.clientY};
      redraw();
    });
    canvas.addEventListener('pointerup', () => { drag = null; });
    const bar = document.createElement('div');
    bar.style.cssText = 'position:absolute;right:4px;top:24px';
    const views = [['from above', 0, 90], ['from the side', 0, 0], ['oblique', 35, 30]];
    for (const [name, azimuth, elevation] of views) {
      const button = document.createElement('button');
      button.textContent = name;
      button.addEventListener('click', () => {
        Object.assign(view, {azimuth: azimuth, elevation: elevation});
        redraw();
      });
      bar.appendChild(button);
    }
    box.appendChild(bar);
    return chart;
  }

  const BUILDERS = {rig, residuals, histogram, vectors, heatmap, lines, ratios};

  // The number of coloured (not grey, not white) pixels a canvas holds: the data drawn, not the
  // axes, grid and text.
  function ink(canvas) {
    const pixels = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    let n = 0;
    for (let k = 0; k < pixels.length; k += 4) {
      const hi = Math.max(pixels[k], pixels[k + 1], pixels[k + 2]);
      const lo = Math.min(pixels[k], pixels[k + 1], pixels[k + 2]);
      if (pixels[k + 3] > 128 && hi - lo > 60) ++n;
    }
    return n;
  }

  // Draws the plots of one container over its PNG; on failure removes what it drew, so the PNG shows.
  function draw(container, data) {
    const ids = container.dataset.plot.split(' ').filter((s) => s !== '').map(Number);
    const width = parseFloat(container.style.width) / Math.max(ids.length, 1);
    const height = parseFloat(container.style.height);
    const boxes = [], charts = [];
    try {
      for (const id of ids) {
        const spec = data.plots[id];
        const build = BUILDERS[spec && spec.kind];
        if (!build) throw new Error(`no plot of kind ${spec && spec.kind}`);
        const box = document.createElement('div');
        box.style.cssText = `position:relative;float:left;width:${width}px;height:${height}px`;
        const canvas = document.createElement('canvas');
        box.appendChild(canvas);
        container.appendChild(box);
        boxes.push(box);
        const chart = build(canvas, spec, data, box);
        chart.rigcalSpec = spec;
        charts.push(chart);
      }
    } catch (e) {
      charts.forEach((c) => c.destroy());
      boxes.forEach((b) => b.remove());
      noteError(`plot ${container.dataset.plot}: ${e.message}`);
      return false;
    }
    for (const img of Array.from(container.querySelectorAll('img'))) img.remove();
    container.dataset.points = charts.reduce((sum, c) => sum + c.data.datasets.reduce(
      (n, d, k) => n + (c.isDatasetVisible(k) ? c.getDatasetMeta(k).data.length : 0), 0), 0);
    container.dataset.drawn = 'yes';
    container.charts = charts;
    return true;
  }

  // The tooltip of the worst view's worst corner in its camera's residual cloud after the solve,
  // as hovering over it shows it.
  function worstHover(data, containers) {
    const worst = data.views[0];
    const o = data.observations[worst.camera];
    const i = o.set.findIndex((set, k) => set === worst.set && o.corner[k] === worst.worst_corner);
    for (const container of containers) {
      for (const chart of container.charts || []) {
        const spec = chart.rigcalSpec;
        if (!spec || spec.kind !== 'residuals' || spec.stage !== 'after' || spec.camera !== worst.camera) continue;
        for (const [d, dataset] of chart.data.datasets.entries()) {
          const index = dataset.data.findIndex((p) => p.i === i);
          if (index < 0) continue;
          chart.tooltip.setActiveElements([{datasetIndex: d, index: index}], {x: 0, y: 0});
          chart.update('none');
          return chart.tooltip.body.flatMap((b) => b.lines).join(' / ');
        }
      }
    }
    return 'not found';
  }

  function build() {
    const containers = Array.from(document.querySelectorAll('div.plot'));
    document.body.dataset.plots = containers.length;
    let drawn = 0;
    try {
      const data = JSON.parse(document.getElementById('rigcal-data').textContent);
      if (typeof Chart === 'undefined') throw new Error('Chart.js is not loaded');
      Chart.defaults.font.family = 'sans-serif';
      for (const container of containers) drawn += draw(container, data) ? 1 : 0;
      const hint = document.createElement('p');
      hint.textContent = 'Plots: hover over a point for its set, camera, corner and residual; click it to open ' +
        'the image; drag the rig to turn it; click a legend entry to hide its points.';
      const heading = document.querySelector('h1');
      if (heading) heading.after(hint);
    } catch (e) {
      noteError(e.message);
    }
    document.body.dataset.plotsDrawn = drawn;
    if (new URLSearchParams(window.location.search).has('check')) {
      for (const container of containers) {
        container.dataset.ink = Array.from(container.querySelectorAll('canvas')).reduce((n, c) => n + ink(c), 0);
      }
      try {
        const data = JSON.parse(document.getElementById('rigcal-data').textContent);
        document.body.dataset.worstHover = worstHover(data, containers);
      } catch (e) {
        noteError(`hover: ${e.message}`);
      }
    }
    document.body.dataset.errors = errors.join(' | ');
    document.body.dataset.report = 'done';
  }

  document.addEventListener('DOMContentLoaded', build);
})();
