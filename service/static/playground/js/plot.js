// A plain 2D-canvas line chart: angular speed against t, one line per method.

const MARGIN = { left: 58, right: 14, top: 14, bottom: 38 };

function niceStep(range, ticks) {
  const raw = range / ticks;
  const power = 10 ** Math.floor(Math.log10(raw));
  return [1, 2, 2.5, 5, 10].map((m) => m * power).find((step) => step >= raw) ?? raw;
}

/** Size the canvas's backing store to its CSS box; returns the 2D context in CSS pixels. */
function context2d(canvas) {
  const ratio = Math.min(window.devicePixelRatio || 1, 2);
  const width = canvas.clientWidth;
  const height = canvas.clientHeight;
  canvas.width = Math.round(width * ratio);
  canvas.height = Math.round(height * ratio);
  const context = canvas.getContext("2d");
  context.setTransform(ratio, 0, 0, ratio, 0, 0);
  return { context, width, height };
}

/**
 * @param {HTMLCanvasElement} canvas
 * @param {Array<{label: string, colour: string, points: Array<[number, number]>}>} series
 * @param {{xLabel: string, yLabel: string, cursor?: number}} options
 */
export function drawPlot(canvas, series, { xLabel, yLabel, cursor }) {
  const { context: g, width, height } = context2d(canvas);
  if (!width || !height) return;
  g.fillStyle = "#ffffff";
  g.fillRect(0, 0, width, height);
  const values = series.flatMap((s) => s.points.map((p) => p[1]));
  const xs = series.flatMap((s) => s.points.map((p) => p[0]));
  const x0 = xs.length ? Math.min(0, ...xs) : 0;
  const x1 = xs.length ? Math.max(1, ...xs) : 1;
  const top = Math.max(1e-9, ...values) * 1.12;
  g.font = "12px system-ui, sans-serif";
  const boxes = []; // every text's box, kept on the canvas (data-labels) for the tests
  const text = (words, x, y) => {
    const w = g.measureText(words).width;
    const left = g.textAlign === "right" ? x - w : g.textAlign === "center" ? x - w / 2 : x;
    const above = g.textBaseline === "top" ? 0 : g.textBaseline === "middle" ? 7 : 12;
    boxes.push({ text: words, left, right: left + w, top: y - above, bottom: y - above + 14 });
    g.fillText(words, x, y);
  };

  // The legend goes right of the plot when there is room, else in rows below it.
  const entries = series.map((s) => ({ ...s, width: g.measureText(s.label).width + 34 }));
  const legendWidth = entries.length ? Math.max(...entries.map((e) => e.width)) + 10 : 0;
  const beside = width - MARGIN.left - MARGIN.right - legendWidth >= 320;
  const legendRows = [];
  if (!beside) {
    for (const entry of entries) {
      const last = legendRows[legendRows.length - 1];
      const used = last ? last.reduce((sum, e) => sum + e.width + 12, 0) : Infinity;
      if (used + entry.width > width - MARGIN.left - MARGIN.right) legendRows.push([entry]);
      else last.push(entry);
    }
  }
  const bottom = MARGIN.bottom + legendRows.length * 18;
  const plotW = width - MARGIN.left - MARGIN.right - (beside ? legendWidth : 0);
  const plotH = Math.max(40, height - MARGIN.top - bottom);
  const px = (x) => MARGIN.left + ((x - x0) / (x1 - x0)) * plotW;
  const py = (y) => MARGIN.top + plotH - (y / top) * plotH;

  g.strokeStyle = "#e3e6eb";
  g.fillStyle = "#4a5260";
  g.lineWidth = 1;
  // As many ticks as fit: about one per 36 px up and one per 60 px across.
  const yStep = niceStep(top, Math.max(2, Math.min(5, Math.floor(plotH / 36))));
  g.textAlign = "right";
  g.textBaseline = "middle";
  for (let k = 0, y = 0; y <= top * (1 + 1e-9); k++, y = k * yStep) {
    g.beginPath(); g.moveTo(MARGIN.left, py(y)); g.lineTo(MARGIN.left + plotW, py(y)); g.stroke();
    text(String(Number(y.toPrecision(4))), MARGIN.left - 6, py(y));
  }
  g.textAlign = "center";
  g.textBaseline = "top";
  const xStep = niceStep(x1 - x0, Math.max(2, Math.min(10, Math.floor(plotW / 60))));
  for (let k = 0, x = x0; x <= x1 + xStep * 1e-9; k++, x = x0 + k * xStep) {
    g.beginPath(); g.moveTo(px(x), MARGIN.top); g.lineTo(px(x), MARGIN.top + plotH); g.stroke();
    text(String(Number(x.toPrecision(4))), px(x), MARGIN.top + plotH + 5);
  }
  g.strokeStyle = "#4a5260";
  g.strokeRect(MARGIN.left, MARGIN.top, plotW, plotH);
  text(xLabel, MARGIN.left + plotW / 2, MARGIN.top + plotH + 22);
  g.save();
  g.translate(14, MARGIN.top + plotH / 2);
  g.rotate(-Math.PI / 2);
  g.textBaseline = "middle";
  g.fillText(yLabel, 0, 0); // turned a quarter: alone in the left margin
  g.restore();

  g.lineWidth = 2.2;
  series.forEach((s, i) => {
    g.strokeStyle = s.colour;
    g.setLineDash(i % 2 ? [7, 4] : []); // overlapping lines stay visible
    g.beginPath();
    s.points.forEach(([x, y], k) => (k ? g.lineTo(px(x), py(y)) : g.moveTo(px(x), py(y))));
    g.stroke();
  });
  g.setLineDash([]);

  // Legend: a line sample and the label of each series.
  g.textAlign = "left";
  g.textBaseline = "middle";
  const legendAt = beside
    ? entries.map((_, i) => [MARGIN.left + plotW + 12, MARGIN.top + 8 + i * 18])
    : legendRows.flatMap((row, r) => {
      let x = MARGIN.left;
      return row.map((entry) => { const at = [x, height - bottom + MARGIN.bottom + r * 18 - 4]; x += entry.width + 12; return at; });
    });
  entries.forEach((s, i) => {
    const [x, y] = legendAt[i];
    g.strokeStyle = s.colour;
    g.lineWidth = 2.2;
    g.setLineDash(i % 2 ? [7, 4] : []);
    g.beginPath(); g.moveTo(x, y); g.lineTo(x + 22, y); g.stroke();
    g.fillStyle = "#1d2330";
    text(s.label, x + 28, y);
  });
  g.setLineDash([]);
  canvas.dataset.labels = JSON.stringify(boxes);

  if (cursor !== undefined) {
    g.strokeStyle = "rgba(20, 24, 31, 0.45)";
    g.lineWidth = 1;
    g.beginPath(); g.moveTo(px(cursor), MARGIN.top); g.lineTo(px(cursor), MARGIN.top + plotH); g.stroke();
  }
}
