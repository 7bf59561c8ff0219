// The head-up display over the front camera: heading tape (0-360 deg), artificial horizon
// (roll, pitch), depth with its setpoint. Drawn on a transparent canvas sized to the video.

import { headingDeg, headingText } from "./heading.js";

const DEG = 180 / Math.PI;

export class Hud {
  constructor(video) {
    const wrap = document.createElement("div");
    wrap.className = "video-wrap";
    video.before(wrap);
    wrap.append(video);
    this.el = document.createElement("div");
    this.el.id = "hud";
    this.canvas = document.createElement("canvas");
    this.el.append(this.canvas);
    wrap.append(this.el);
    this.wrap = wrap;
    new ResizeObserver(() => { this.dirty = true; }).observe(wrap);
    this.dirty = true;
  }

  draw(s, p) {
    const cv = this.canvas, dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, this.el.clientWidth), h = Math.max(1, this.el.clientHeight);
    if (cv.width !== Math.round(w * dpr) || cv.height !== Math.round(h * dpr)) {
      cv.width = Math.round(w * dpr); cv.height = Math.round(h * dpr);
    }
    const c = cv.getContext("2d");
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    c.clearRect(0, 0, w, h);
    const big = Math.max(12, Math.min(28, w / 22));
    const ink = "#fff";
    c.lineWidth = 2; c.strokeStyle = ink; c.fillStyle = ink;
    c.shadowColor = "#000"; c.shadowBlur = 3;
    // heading tape: +-45 deg across the top
    const hdg = headingDeg(s.yaw_rad);
    const cx = w / 2, tapeY = big + 8, pxPerDeg = (w * 0.6) / 90;
    c.font = `bold ${Math.round(big * 0.6)}px system-ui`; c.textAlign = "center";
    if (Number.isFinite(hdg)) {
      for (let d = Math.ceil((hdg - 45) / 5) * 5; d <= hdg + 45; d += 5) {
        const x = cx + (d - hdg) * pxPerDeg, len = d % 30 === 0 ? 10 : 5;
        c.beginPath(); c.moveTo(x, tapeY); c.lineTo(x, tapeY + len); c.stroke();
        if (d % 30 === 0) {
          const dd = ((d % 360) + 360) % 360;
          c.fillText({ 0: "N", 90: "E", 180: "S", 270: "W" }[dd] ?? String(dd), x, tapeY + len + big * 0.6);
        }
      }
    }
    c.beginPath(); c.moveTo(cx, tapeY - 2); c.lineTo(cx - 6, tapeY - 10); c.lineTo(cx + 6, tapeY - 10); c.closePath(); c.fill();
    c.font = `bold ${Math.round(big)}px system-ui`;
    c.fillText(`HDG ${headingText(s.yaw_rad)}`, cx, tapeY - 12);
    // horizon: 30 deg of pitch = a quarter of the height
    const roll = Number.isFinite(s.roll_rad) ? s.roll_rad : 0, pitch = Number.isFinite(s.pitch_rad) ? s.pitch_rad : 0;
    c.save(); c.translate(cx, h / 2); c.rotate(-roll);
    const off = pitch * DEG * (h / 4) / 30;
    c.beginPath(); c.moveTo(-w * 0.3, off); c.lineTo(-w * 0.06, off); c.moveTo(w * 0.06, off); c.lineTo(w * 0.3, off); c.stroke();
    c.restore();
    c.lineWidth = 3;
    c.beginPath(); c.moveTo(cx - 40, h / 2); c.lineTo(cx - 12, h / 2); c.lineTo(cx, h / 2 + 8); c.lineTo(cx + 12, h / 2); c.lineTo(cx + 40, h / 2); c.stroke();
    c.textAlign = "left"; c.font = `bold ${Math.round(big * 0.75)}px system-ui`;
    const f1 = (v) => (Number.isFinite(v) ? (v * DEG).toFixed(1) : "--");
    c.fillText(`R ${f1(s.roll_rad)}°`, 8, h - 10 - big);
    c.fillText(`P ${f1(s.pitch_rad)}°`, 8, h - 10);
    // depth, right
    c.textAlign = "right"; c.font = `bold ${Math.round(big)}px system-ui`;
    c.fillText(Number.isFinite(s.z_m) ? `${s.z_m.toFixed(2)} m` : "-- m", w - 8, h / 2);
    c.font = `bold ${Math.round(big * 0.6)}px system-ui`;
    c.fillText("DEPTH", w - 8, h / 2 - big);
    if (Number.isFinite(p.depth_setpoint_m)) c.fillText(`set ${p.depth_setpoint_m.toFixed(1)} m`, w - 8, h / 2 + big * 0.8);
    c.fillText((p.mode || "?").toUpperCase(), w - 8, h - 10);
    c.shadowBlur = 0;
  }
}
