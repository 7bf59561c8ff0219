// The navigation map: T frame, north up, east right, metres. Drawn on a canvas.
// Shows the pilot's mission, the draft/preview, waypoint acceptance circles, the estimated ROV
// (heading arrow, trail, 1-sigma position circle), the true track from sim/truth and the
// overhead tracker's track (tracker/position) beside the estimate.

import { SIGMA_COLOURS, sigmaLevel, trackSpacing } from "./uncertainty.js";

const TRAIL_MAX = 2000;

export class NavMap {
  constructor(canvas, onClick) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.onClick = onClick;
    this.scale = 20; // px per metre
    this.center = { x: 0, y: 0 }; // T-frame point at the canvas centre (x north, y east)
    this.follow = false;
    this.mission = []; // the pilot's current mission
    this.draft = []; // waypoints being edited or previewed
    this.waypointIndex = -1;
    this.handles = false; // draw the + insert handles at the middle of the draft's legs (editor.js)
    this.est = null; // {x, y, yaw, sigma}
    this.truth = null;
    this.trail = [];
    this.truthTrail = [];
    this.tracked = null; // {x, y, sigma} from the overhead tracker
    this.trackedTrail = [];
    this.dirty = true;
    this._drag = null;
    canvas.addEventListener("wheel", (e) => this._wheel(e), { passive: false });
    canvas.addEventListener("pointerdown", (e) => this._down(e));
    canvas.addEventListener("pointermove", (e) => this._move(e));
    canvas.addEventListener("pointerup", (e) => this._up(e));
    const loop = () => { if (this.dirty) this.draw(); requestAnimationFrame(loop); };
    requestAnimationFrame(loop);
  }

  // canvas px <-> T frame (x north up, y east right)
  toScreen(p) {
    const w = this.canvas.width, h = this.canvas.height;
    return { u: w / 2 + (p.y - this.center.y) * this.scale, v: h / 2 - (p.x - this.center.x) * this.scale };
  }
  toWorld(u, v) {
    const w = this.canvas.width, h = this.canvas.height;
    return { x: this.center.x - (v - h / 2) / this.scale, y: this.center.y + (u - w / 2) / this.scale };
  }
  _eventPx(e) {
    const r = this.canvas.getBoundingClientRect();
    return { u: (e.clientX - r.left) * this.canvas.width / r.width, v: (e.clientY - r.top) * this.canvas.height / r.height };
  }
  _wheel(e) {
    e.preventDefault();
    const { u, v } = this._eventPx(e);
    const before = this.toWorld(u, v);
    this.scale = Math.min(400, Math.max(0.5, this.scale * (e.deltaY < 0 ? 1.2 : 1 / 1.2)));
    const after = this.toWorld(u, v);
    this.center.x += before.x - after.x;
    this.center.y += before.y - after.y;
    this.dirty = true;
  }
  _down(e) { this._drag = { ...this._eventPx(e), moved: false, cx: this.center.x, cy: this.center.y }; }
  _move(e) {
    if (!this._drag || !(e.buttons & 1)) return;
    const p = this._eventPx(e);
    const du = p.u - this._drag.u, dv = p.v - this._drag.v;
    if (Math.hypot(du, dv) > 4) this._drag.moved = true;
    if (this._drag.moved) {
      this.center.x = this._drag.cx + dv / this.scale;
      this.center.y = this._drag.cy - du / this.scale;
      this.dirty = true;
    }
  }
  _up(e) {
    const d = this._drag;
    this._drag = null;
    if (d && !d.moved && e.button === 0) {
      const p = this._eventPx(e);
      const w = this.toWorld(p.u, p.v);
      this.onClick(Math.round(w.x * 10) / 10, Math.round(w.y * 10) / 10, e);
    }
  }

  setEstimate(s) {
    this.est = s;
    const last = this.trail[this.trail.length - 1];
    if (!last || Math.hypot(last.x - s.x, last.y - s.y) > 0.05) {
      this.trail.push({ x: s.x, y: s.y });
      if (this.trail.length > TRAIL_MAX) this.trail.shift();
    }
    if (this.follow) this.center = { x: s.x, y: s.y };
    this.dirty = true;
  }
  setTruth(s) {
    this.truth = s;
    const last = this.truthTrail[this.truthTrail.length - 1];
    if (!last || Math.hypot(last.x - s.x, last.y - s.y) > 0.05) {
      this.truthTrail.push({ x: s.x, y: s.y });
      if (this.truthTrail.length > TRAIL_MAX) this.truthTrail.shift();
    }
    this.dirty = true;
  }
  setTracked(s) {
    this.tracked = s;
    const last = this.trackedTrail[this.trackedTrail.length - 1];
    if (!last || Math.hypot(last.x - s.x, last.y - s.y) > 0.02) {
      this.trackedTrail.push({ x: s.x, y: s.y });
      if (this.trackedTrail.length > TRAIL_MAX) this.trackedTrail.shift();
    }
    this.dirty = true;
  }
  clearTrail() { this.trail = []; this.truthTrail = []; this.trackedTrail = []; this.dirty = true; }

  fit() {
    const pts = [...this.mission, ...this.draft.map((w) => w), ...this.trail.slice(-200)];
    if (this.est) pts.push({ x_m: this.est.x, y_m: this.est.y });
    const xs = pts.map((p) => p.x_m ?? p.x), ys = pts.map((p) => p.y_m ?? p.y);
    if (!xs.length) { this.center = { x: 0, y: 0 }; this.scale = 20; this.dirty = true; return; }
    const minX = Math.min(...xs), maxX = Math.max(...xs), minY = Math.min(...ys), maxY = Math.max(...ys);
    this.center = { x: (minX + maxX) / 2, y: (minY + maxY) / 2 };
    const span = Math.max(maxX - minX, (maxY - minY) * this.canvas.height / this.canvas.width, 4);
    this.scale = Math.min(400, Math.max(0.5, 0.8 * this.canvas.height / span));
    this.dirty = true;
  }

  draw() {
    this.dirty = false;
    const c = this.ctx, w = this.canvas.width, h = this.canvas.height;
    c.fillStyle = "#fff";
    c.fillRect(0, 0, w, h);
    this._grid();
    this._path(this.mission, "#000", [], true);
    this._path(this.draft, "#0033cc", [8, 5], false);
    this._line(this.truthTrail, "#08801f", [4, 4], 2);
    this._line(this.trail, "#c05000", [], 2);
    this._line(this.trackedTrail, "#7a1fa2", [1, 3], 2);
    this.canvas.dataset.tracked = String(this.trackedTrail.length);
    if (this.tracked) {
      const p = this.toScreen(this.tracked);
      c.strokeStyle = "#7a1fa2"; c.lineWidth = 2;
      c.beginPath(); c.arc(p.u, p.v, Math.max(4, this.tracked.sigma * this.scale), 0, 2 * Math.PI); c.stroke();
    }
    if (this.truth) this._rov(this.truth.x, this.truth.y, this.truth.yaw, "#08801f", null);
    if (this.est) this._rov(this.est.x, this.est.y, this.est.yaw, this.staleText ? "#9a9a9a" : "#c05000", this.est.sigma);
    if (this.est && this.staleText) this._staleLabel(this.est); // banners.js sets staleText
    c.fillStyle = "#000";
    c.font = "bold 13px system-ui";
    c.fillText("N ↑", w - 38, 18);
    this._scaleBar();
  }

  _grid() {
    const c = this.ctx, w = this.canvas.width, h = this.canvas.height;
    const steps = [0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500];
    this.gridStep = steps.find((s) => s * this.scale >= 40) || 1000;
    const tl = this.toWorld(0, 0), br = this.toWorld(w, h);
    c.lineWidth = 1;
    c.font = "11px system-ui";
    c.fillStyle = "#444";
    for (let x = Math.floor(br.x / this.gridStep) * this.gridStep; x <= tl.x; x += this.gridStep) {
      const { v } = this.toScreen({ x, y: 0 });
      c.strokeStyle = Math.abs(x) < 1e-9 ? "#777" : "#ddd";
      c.beginPath(); c.moveTo(0, v); c.lineTo(w, v); c.stroke();
      c.fillText(`${+x.toFixed(1)}`, 2, v - 2);
    }
    for (let y = Math.floor(tl.y / this.gridStep) * this.gridStep; y <= br.y; y += this.gridStep) {
      const { u } = this.toScreen({ x: 0, y });
      c.strokeStyle = Math.abs(y) < 1e-9 ? "#777" : "#ddd";
      c.beginPath(); c.moveTo(u, 0); c.lineTo(u, h); c.stroke();
      c.fillText(`${+y.toFixed(1)}`, u + 2, h - 3);
    }
  }

  _scaleBar() {
    const c = this.ctx, h = this.canvas.height;
    const px = this.gridStep * this.scale;
    c.strokeStyle = "#000"; c.lineWidth = 3;
    c.beginPath(); c.moveTo(40, h - 20); c.lineTo(40 + px, h - 20); c.stroke();
    c.fillStyle = "#000"; c.font = "bold 12px system-ui";
    c.fillText(`${this.gridStep} m`, 44, h - 25);
  }

  _line(pts, color, dash, width) {
    if (pts.length < 2) return;
    const c = this.ctx;
    c.strokeStyle = color; c.lineWidth = width; c.setLineDash(dash);
    c.beginPath();
    pts.forEach((p, i) => { const s = this.toScreen(p); i ? c.lineTo(s.u, s.v) : c.moveTo(s.u, s.v); });
    c.stroke();
    c.setLineDash([]);
  }

  _path(wps, color, dash, isMission) {
    const pts = wps.map((wp) => ({ x: wp.x_m, y: wp.y_m }));
    this._line(pts, color, dash, 2);
    const c = this.ctx;
    wps.forEach((wp, i) => {
      const s = this.toScreen({ x: wp.x_m, y: wp.y_m });
      const current = isMission && i === this.waypointIndex;
      c.strokeStyle = color; c.lineWidth = current ? 3 : 1.5; c.setLineDash(dash);
      c.fillStyle = current ? "rgba(255, 200, 0, 0.35)" : "rgba(0, 0, 0, 0.04)";
      c.beginPath(); c.arc(s.u, s.v, Math.max(3, wp.radius_m * this.scale), 0, 2 * Math.PI);
      c.fill(); c.stroke(); c.setLineDash([]);
      c.fillStyle = color;
      c.beginPath(); c.arc(s.u, s.v, 3, 0, 2 * Math.PI); c.fill();
      c.font = "bold 12px system-ui";
      // mission labels above the point, draft labels below, so both read when they coincide
      c.fillText(`${i}${isMission ? "" : "'"} ${wp.z_m.toFixed(1)}m`, s.u + 6, isMission ? s.v - 6 : s.v + 16);
    });
    if (!isMission && this.handles) this._insertHandles(wps, color);
  }

  _insertHandles(wps, color) {
    const c = this.ctx;
    for (let i = 0; i + 1 < wps.length; i += 1) {
      const s = this.toScreen({ x: (wps[i].x_m + wps[i + 1].x_m) / 2, y: (wps[i].y_m + wps[i + 1].y_m) / 2 });
      c.fillStyle = "#fff"; c.strokeStyle = color; c.lineWidth = 1.5;
      c.fillRect(s.u - 5, s.v - 5, 10, 10); c.strokeRect(s.u - 5, s.v - 5, 10, 10);
      c.beginPath(); c.moveTo(s.u - 3, s.v); c.lineTo(s.u + 3, s.v); c.moveTo(s.u, s.v - 3); c.lineTo(s.u, s.v + 3); c.stroke();
    }
  }

  _staleLabel(est) {
    const c = this.ctx, s = this.toScreen({ x: est.x, y: est.y });
    c.font = "bold 13px system-ui"; c.fillStyle = "#000";
    c.fillText(this.staleText.toUpperCase(), s.u + 14, s.v + 4);
  }

  _rov(x, y, yaw, color, sigma) {
    const c = this.ctx, s = this.toScreen({ x, y });
    if (sigma !== null && sigma !== undefined && Number.isFinite(sigma) && sigma > 0) {
      // coloured against the mission's track spacing; a ring only once it outgrows the view,
      // so a large sigma never tints the whole map (uncertainty.js)
      const spacing = trackSpacing(this.mission.length ? this.mission : this.draft);
      const level = sigmaLevel(sigma, spacing), ring = SIGMA_COLOURS[level], r = sigma * this.scale;
      this.canvas.dataset.sigmaLevel = level;
      c.strokeStyle = ring; c.lineWidth = 2.5; c.setLineDash([6, 4]);
      c.beginPath(); c.arc(s.u, s.v, r, 0, 2 * Math.PI);
      if (r < 0.25 * Math.min(this.canvas.width, this.canvas.height)) {
        c.fillStyle = `${ring}1a`; c.fill();
      }
      c.stroke();
      c.setLineDash([]);
      c.fillStyle = ring; c.font = "bold 12px system-ui";
      c.fillText(`σ ${sigma.toFixed(1)} m${Number.isFinite(spacing) ? ` / spacing ${spacing.toFixed(1)} m` : ""}`, s.u + 12, s.v + 22);
    }
    // yaw 0 = north (screen up), positive clockwise: screen angle = yaw
    c.save(); c.translate(s.u, s.v); c.rotate(yaw);
    c.fillStyle = color; c.strokeStyle = "#000"; c.lineWidth = 1.5;
    c.beginPath(); c.moveTo(0, -14); c.lineTo(8, 10); c.lineTo(0, 5); c.lineTo(-8, 10); c.closePath();
    c.fill(); c.stroke(); c.restore();
  }
}
