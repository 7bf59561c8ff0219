// Depth gauge, attitude indicator (roll/pitch) and compass (heading), drawn on canvases by
// hand. Angles in radians in, degrees on screen.

const DEG = 180 / Math.PI;

export function drawDepth(canvas, depthM, setpointM, maxM = 10) {
  const c = canvas.getContext("2d"), w = canvas.width, h = canvas.height;
  const top = 14, bottom = h - 30, x0 = 46, bw = 26;
  // Full scale grows in steps so a deep dive stays on the gauge.
  for (const m of [5, 10, 20, 30, 60]) { maxM = m; if ((depthM ?? 0) <= m * 0.95 && (setpointM ?? 0) <= m) break; }
  const yOf = (d) => top + (bottom - top) * Math.min(Math.max(d / maxM, 0), 1);
  c.fillStyle = "#fff"; c.fillRect(0, 0, w, h);
  c.fillStyle = "#cfe3ff"; c.fillRect(x0, top, bw, bottom - top);
  c.strokeStyle = "#000"; c.lineWidth = 2; c.strokeRect(x0, top, bw, bottom - top);
  c.font = "11px system-ui"; c.fillStyle = "#000"; c.lineWidth = 1;
  const step = maxM / 5;
  for (let d = 0; d <= maxM + 1e-9; d += step) {
    const y = yOf(d);
    c.beginPath(); c.moveTo(x0 - 6, y); c.lineTo(x0, y); c.stroke();
    c.fillText(`${+d.toFixed(1)}`, 4, y + 4);
  }
  if (Number.isFinite(setpointM)) {
    const y = yOf(setpointM);
    c.strokeStyle = "#0033cc"; c.lineWidth = 3;
    c.beginPath(); c.moveTo(x0 - 4, y); c.lineTo(x0 + bw + 10, y); c.stroke();
  }
  if (Number.isFinite(depthM)) {
    const y = yOf(depthM);
    c.fillStyle = "#c05000";
    c.beginPath(); c.moveTo(x0 + bw + 2, y); c.lineTo(x0 + bw + 16, y - 7); c.lineTo(x0 + bw + 16, y + 7); c.fill();
    c.fillRect(x0, y - 2, bw, 4);
  }
  c.fillStyle = "#000"; c.font = "bold 16px system-ui";
  c.fillText(Number.isFinite(depthM) ? `${depthM.toFixed(2)} m` : "-- m", 4, h - 8);
}

export function drawAttitude(canvas, rollRad, pitchRad) {
  const c = canvas.getContext("2d"), w = canvas.width, h = canvas.height, r = w / 2 - 4;
  const roll = Number.isFinite(rollRad) ? rollRad : 0, pitch = Number.isFinite(pitchRad) ? pitchRad : 0;
  c.fillStyle = "#fff"; c.fillRect(0, 0, w, h);
  c.save(); c.translate(w / 2, h / 2);
  c.beginPath(); c.arc(0, 0, r, 0, 2 * Math.PI); c.clip();
  c.rotate(-roll);
  const off = pitch * DEG * (r / 45); // 45 deg of pitch = radius
  c.fillStyle = "#7fb8ff"; c.fillRect(-2 * r, -2 * r + off, 4 * r, 2 * r);
  c.fillStyle = "#b88a4a"; c.fillRect(-2 * r, off, 4 * r, 2 * r);
  c.strokeStyle = "#000"; c.lineWidth = 1; c.font = "10px system-ui"; c.fillStyle = "#000";
  for (const p of [-30, -20, -10, 10, 20, 30]) {
    const y = off - p * (r / 45);
    c.beginPath(); c.moveTo(-15, y); c.lineTo(15, y); c.stroke();
    c.fillText(`${p}`, 18, y + 3);
  }
  c.lineWidth = 2; c.beginPath(); c.moveTo(-2 * r, off); c.lineTo(2 * r, off); c.stroke();
  c.restore();
  c.save(); c.translate(w / 2, h / 2);
  c.strokeStyle = "#000"; c.lineWidth = 4;
  c.beginPath(); c.moveTo(-40, 0); c.lineTo(-12, 0); c.lineTo(0, 8); c.lineTo(12, 0); c.lineTo(40, 0); c.stroke();
  c.restore();
  c.strokeStyle = "#000"; c.lineWidth = 2; c.beginPath(); c.arc(w / 2, h / 2, r, 0, 2 * Math.PI); c.stroke();
  c.fillStyle = "#000"; c.font = "bold 12px system-ui";
  c.fillText(`R ${(roll * DEG).toFixed(1)}°`, 4, 12);
  c.fillText(`P ${(pitch * DEG).toFixed(1)}°`, w - 58, 12);
}

export function drawCompass(canvas, yawRad, setpointRad) {
  const c = canvas.getContext("2d"), w = canvas.width, h = canvas.height, r = w / 2 - 6;
  c.fillStyle = "#fff"; c.fillRect(0, 0, w, h);
  c.save(); c.translate(w / 2, h / 2);
  c.strokeStyle = "#000"; c.lineWidth = 2; c.beginPath(); c.arc(0, 0, r, 0, 2 * Math.PI); c.stroke();
  c.font = "bold 12px system-ui"; c.fillStyle = "#000"; c.textAlign = "center";
  for (let d = 0; d < 360; d += 30) {
    const a = d / DEG;
    c.beginPath(); c.moveTo(Math.sin(a) * r, -Math.cos(a) * r);
    c.lineTo(Math.sin(a) * (r - 8), -Math.cos(a) * (r - 8)); c.stroke();
    const label = { 0: "N", 90: "E", 180: "S", 270: "W" }[d] ?? `${d}`;
    c.fillText(label, Math.sin(a) * (r - 18), -Math.cos(a) * (r - 18) + 4);
  }
  const needle = (a, color, len, width) => {
    c.strokeStyle = color; c.lineWidth = width;
    c.beginPath(); c.moveTo(0, 0); c.lineTo(Math.sin(a) * len, -Math.cos(a) * len); c.stroke();
  };
  if (Number.isFinite(setpointRad)) needle(setpointRad, "#0033cc", r - 10, 2);
  if (Number.isFinite(yawRad)) needle(yawRad, "#c05000", r - 4, 4);
  c.restore();
  c.textAlign = "left"; c.font = "bold 12px system-ui"; c.fillStyle = "#000";
  const deg = Number.isFinite(yawRad) ? (((yawRad * DEG) % 360) + 360) % 360 : NaN;
  c.fillText(Number.isFinite(deg) ? `HDG ${deg.toFixed(1)}°` : "HDG --", 4, 12);
}
