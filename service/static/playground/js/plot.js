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
  const legendWidth = series.length ? Math.max(...series.map((s) => g.measureText(s.label).width)) + 44 : 0;
  const plotW = width - MARGIN.left - MARGIN.right - legendWidth;
  const plotH = height - MARGIN.top - MARGIN.bottom;
  const px = (x) => MARGIN.left + ((x - x0) / (x1 - x0)) * plotW;
  const py = (y) => MARGIN.top + plotH - (y / top) * plotH;

  g.font = "12px system-ui, sans-serif";
  g.strokeStyle = "#e3e6eb";
  g.fillStyle = "#4a5260";
  g.lineWidth = 1;
  const yStep = niceStep(top, 5);
  g.textAlign = "right";
  g.textBaseline = "middle";
  for (let k = 0, y = 0; y <= top * (1 + 1e-9); k++, y = k * yStep) {
    g.beginPath(); g.moveTo(MARGIN.left, py(y)); g.lineTo(MARGIN.left + plotW, py(y)); g.stroke();
    g.fillText(String(Number(y.toPrecision(4))), MARGIN.left - 6, py(y));
  }
  g.textAlign = "center";
  g.textBaseline = "top";
  const xStep = niceStep(x1 - x0, 10);
  for (let k = 0, x = x0; x <= x1 + xStep * 1e-9; k++, x = x0 + k * xStep) {
    g.beginPath(); g.moveTo(px(x), MARGIN.top); g.lineTo(px(x), MARGIN.top + plotH); g.stroke();
    g.fillText(String(Number(x.toPrecision(4))), px(x), MARGIN.top + plotH + 5);
  }
  g.strokeStyle = "#4a5260";
  g.strokeRect(MARGIN.left, MARGIN.top, plotW, plotH);
  g.fillText(xLabel, MARGIN.left + plotW / 2, height - 16);
  g.save();
  g.translate(14, MARGIN.top + plotH / 2);
  g.rotate(-Math.PI / 2);
  g.textBaseline = "middle";
  g.fillText(yLabel, 0, 0);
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

  // Legend, right of the plot.
  g.textAlign = "left";
  g.textBaseline = "middle";
  series.forEach((s, i) => {
    const x = MARGIN.left + plotW + 12;
    const y = MARGIN.top + 8 + i * 18;
    g.strokeStyle = s.colour;
    g.lineWidth = 2.2;
    g.setLineDash(i % 2 ? [7, 4] : []);
    g.beginPath(); g.moveTo(x, y); g.lineTo(x + 22, y); g.stroke();
    g.fillStyle = "#1d2330";
    g.fillText(s.label, x + 28, y);
  });
  g.setLineDash([]);

  if (cursor !== undefined) {
    g.strokeStyle = "rgba(20, 24, 31, 0.45)";
    g.lineWidth = 1;
    g.beginPath(); g.moveTo(px(cursor), MARGIN.top); g.lineTo(px(cursor), MARGIN.top + plotH); g.stroke();
  }
}
