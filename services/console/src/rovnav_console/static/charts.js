// Strip charts with uPlot (vendored, window.uPlot): roll, pitch, heading (filtered and
// unfiltered) and thrust (demanded and written). Drag selects a time span to zoom into, the wheel
// zooms about the cursor, shift+drag pans; the legend reads out the values under the cursor.
// Zooming or panning pauses following; double-click or "Follow" goes back to the newest data.
// All charts share one time axis (browser receipt time, s) and one cursor.

import { headingDeg } from "./heading.js";

const DEG = 180 / Math.PI;
const KEEP_S = 300; // history kept (and reachable by panning)
const SPAN_S = 30; // what a following chart shows
const MIN_DT_S = 0.05; // at most 20 points a second per chart
const FILTERED = "#0033cc", RAW = "#d05a00";

const deg1 = (unit) => (u, v) => (v == null ? "--" : `${v.toFixed(1)}${unit}`);

const CHARTS = [
  { id: "roll", title: "roll °", series: [["filtered", FILTERED], ["unfiltered", RAW]], unit: "°" },
  { id: "pitch", title: "pitch °", series: [["filtered", FILTERED], ["unfiltered", RAW]], unit: "°" },
  { id: "heading", title: "heading °", series: [["filtered", FILTERED], ["compass", RAW]], unit: "°", range: [0, 360] },
  // normalized force: at least +-0.2 shown, so neutral is a line at 0, not a 0-100 scale
  { id: "thrust", title: "port / vertical thrust", unit: "",
    range: (u, lo, hi) => [Math.min(lo ?? 0, -0.2), Math.max(hi ?? 0, 0.2)],
    series: [["port demanded", FILTERED], ["port written", RAW], ["vertical demanded", "#7a00a8"], ["vertical written", "#08801f"]] },
];

class Series {
  constructor(n) { this.cols = [[], ...Array.from({ length: n }, () => [])]; this.lastT = -Infinity; }
  push(t, values, breakAt = null) {
    if (t - this.lastT < MIN_DT_S) return false;
    const cols = this.cols;
    // a wrap of a heading (359 -> 0) is not a line across the chart: a gap instead
    if (breakAt !== null && cols[0].length) {
      const jump = values.some((v, i) => Math.abs(v - cols[i + 1][cols[0].length - 1]) > breakAt);
      if (jump) { cols[0].push((t + this.lastT) / 2); values.forEach((_, i) => cols[i + 1].push(null)); }
    }
    cols[0].push(t); values.forEach((v, i) => cols[i + 1].push(Number.isFinite(v) ? v : null));
    this.lastT = t;
    let drop = 0;
    while (drop < cols[0].length && cols[0][drop] < t - KEEP_S) drop += 1;
    if (drop) for (const c of cols) c.splice(0, drop);
    return true;
  }
}

export class ChartGroup {
  constructor(container, uPlotLib = window.uPlot) {
    this.uPlot = uPlotLib;
    this.follow = true;
    this.charts = {};
    this.data = {};
    this._syncing = false;
    const bar = document.createElement("div");
    bar.className = "buttons chart-bar";
    bar.innerHTML = `<button id="btn-chart-follow" type="button" class="active">Follow</button>
      <span id="chart-state" class="dim">following the newest ${SPAN_S} s · drag to zoom, wheel zooms, shift+drag pans</span>`;
    container.append(bar);
    this.followBtn = bar.querySelector("#btn-chart-follow");
    this.stateEl = bar.querySelector("#chart-state");
    this.followBtn.addEventListener("click", () => this.setFollow(true));
    for (const spec of CHARTS) {
      const el = document.createElement("div");
      el.className = "chart";
      el.dataset.chart = spec.id;
      container.append(el);
      this.data[spec.id] = new Series(spec.series.length);
      this.charts[spec.id] = this._make(el, spec, container.clientWidth || 380);
    }
    this._resize = new ResizeObserver(() => this.resize(container.clientWidth));
    this._resize.observe(container);
    setInterval(() => this.redraw(), 200);
  }

  _make(el, spec, width) {
    const fmt = deg1(spec.unit);
    const opts = {
      width, height: 110, title: spec.title,
      cursor: { sync: { key: "rovnav" }, drag: { x: true, y: false, setScale: true } },
      scales: { x: { time: true }, y: spec.range ? { range: spec.range } : { auto: true } },
      axes: [{ size: 28 }, { size: 44 }],
      series: [{ value: "{HH}:{mm}:{ss}" }, ...spec.series.map(([label, color], i) =>
        ({ label, stroke: color, width: i === 0 ? 2 : 1.5, value: spec.unit ? fmt : (u, v) => (v == null ? "--" : v.toFixed(2)) }))],
      hooks: {
        setSelect: [(u) => { if (u.select.width > 0) this.setFollow(false); }],
        setScale: [(u, key) => { if (key === "x") this._syncX(u); }],
      },
    };
    const u = new this.uPlot(opts, this.data[spec.id].cols, el);
    const over = u.over;
    over.addEventListener("dblclick", () => this.setFollow(true));
    over.addEventListener("wheel", (e) => {
      e.preventDefault();
      const { min, max } = u.scales.x;
      if (min == null) return;
      const at = u.posToVal(e.offsetX, "x"), k = e.deltaY < 0 ? 0.8 : 1.25;
      this.setFollow(false);
      u.setScale("x", { min: at - (at - min) * k, max: at + (max - at) * k });
    }, { passive: false });
    // shift+drag pans: the time under the pointer stays under it
    over.addEventListener("mousedown", (e) => {
      if (!e.shiftKey) return;
      e.preventDefault(); e.stopPropagation();
      const { min, max } = u.scales.x, x0 = e.clientX, perPx = (max - min) / over.clientWidth;
      this.setFollow(false);
      const move = (ev) => u.setScale("x", { min: min - (ev.clientX - x0) * perPx, max: max - (ev.clientX - x0) * perPx });
      const up = () => { window.removeEventListener("mousemove", move); window.removeEventListener("mouseup", up); };
      window.addEventListener("mousemove", move);
      window.addEventListener("mouseup", up);
    }, true);
    return u;
  }

  _syncX(src) {
    if (this._syncing) return;
    this._syncing = true;
    const { min, max } = src.scales.x;
    for (const u of Object.values(this.charts)) if (u !== src) u.setScale("x", { min, max });
    this._syncing = false;
  }

  setFollow(on) {
    this.follow = on;
    this.followBtn.classList.toggle("active", on);
    this.stateEl.textContent = on ? `following the newest ${SPAN_S} s · drag to zoom, wheel zooms, shift+drag pans`
      : "paused on a time span: double-click or Follow for the newest data";
    if (on) this.redraw();
  }

  resize(width) {
    if (!width) return;
    for (const u of Object.values(this.charts)) if (Math.abs(u.width - width) > 2) u.setSize({ width, height: 110 });
  }

  clear() {
    for (const [id, s] of Object.entries(this.data)) this.data[id] = new Series(s.cols.length - 1);
    this.redraw();
  }

  // One sample of the page's vehicle.
  onSample(topic, d) {
    const t = Date.now() / 1000;
    if (topic === "estimator/state") {
      this.data.roll.push(t, [d.roll_rad * DEG, d.roll_unfiltered_rad * DEG]);
      this.data.pitch.push(t, [d.pitch_rad * DEG, d.pitch_unfiltered_rad * DEG]);
      this.data.heading.push(t, [headingDeg(d.yaw_rad), headingDeg(d.yaw_unfiltered_rad)], 180);
    } else if (topic === "pilot/thrusters") {
      this.demand = d;
    } else if (topic === "gateway/thrusters") {
      const dm = this.demand || {};
      this.data.thrust.push(t, [dm.port, d.port, dm.vertical, d.vertical]);
    }
  }

  redraw() {
    const now = Date.now() / 1000;
    this._syncing = true; // every chart gets its own range here: no syncing back and forth
    try {
      for (const [id, u] of Object.entries(this.charts)) {
        u.setData(this.data[id].cols, false);
        if (this.follow) u.setScale("x", { min: now - SPAN_S, max: now });
      }
    } finally { this._syncing = false; }
  }
}
