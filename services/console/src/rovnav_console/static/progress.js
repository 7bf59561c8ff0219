// Mission progress from pilot/status: the waypoint, the distance to it (the pilot publishes
// it), what is left of the mission, an ETA at the speed the estimator assumes, percent done, and
// the pilot's reason for what it does, in plain view.

const $ = (id) => document.getElementById(id);
const leg = (a, b) => Math.hypot(b.x_m - a.x_m, b.y_m - a.y_m);

// Along-track figures of a mission (the pilot's waypoints) with the vehicle heading for waypoint
// `index`, `toGo` metres away. Legs are waypoint to waypoint; the way to the first waypoint is
// not part of the mission's length. Returns {total_m, left_m, done} (done 0..1).
export function progress(waypoints, index, toGo, complete = false) {
  const n = waypoints.length;
  let total = 0;
  for (let i = 1; i < n; i += 1) total += leg(waypoints[i - 1], waypoints[i]);
  if (!n) return { total_m: 0, left_m: NaN, done: NaN };
  if (complete || index >= n) return { total_m: total, left_m: 0, done: 1 };
  const i = Math.max(0, index);
  const d = Number.isFinite(toGo) ? Math.max(0, toGo) : 0;
  let after = 0; // legs after the current waypoint
  for (let k = i + 1; k < n; k += 1) after += leg(waypoints[k - 1], waypoints[k]);
  const current = i > 0 ? Math.min(d, leg(waypoints[i - 1], waypoints[i])) : 0;
  const left = after + current;
  const done = total > 0 ? Math.min(1, Math.max(0, 1 - left / total)) : (i > 0 ? 1 : 0);
  return { total_m: total, left_m: i === 0 ? after + d : left, done };
}

export function etaText(seconds) {
  if (!Number.isFinite(seconds) || seconds < 0) return "--";
  const s = Math.round(seconds);
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), r = s % 60;
  const two = (v) => String(v).padStart(2, "0");
  return h ? `${h}:${two(m)}:${two(r)}` : `${m}:${two(r)}`;
}

// p: pilot/status, s: estimator/state (for the speed), waypoints: the pilot's mission
export function renderProgress(p, s, waypoints) {
  const el = $("mission-progress"), reason = $("pilot-reason");
  reason.textContent = p.reason ? `pilot: ${p.reason}` : "";
  if (!p.waypoints_total) { el.textContent = "no mission"; el.dataset.done = ""; return; }
  const r = progress(waypoints || [], p.waypoint_index, p.distance_to_waypoint_m, p.mission_complete);
  const speed = s && Number.isFinite(s.speed_m_s) ? s.speed_m_s : NaN;
  const eta = speed > 0.02 ? r.left_m / speed : NaN;
  const pct = Number.isFinite(r.done) ? `${Math.round(r.done * 100)} %` : "--";
  el.dataset.done = Number.isFinite(r.done) ? String(Math.round(r.done * 100)) : "";
  if (p.mission_complete) { el.textContent = `mission complete · ${p.waypoints_total} waypoints · 100 %`; return; }
  const toGo = Number.isFinite(p.distance_to_waypoint_m) && p.mode === "auto"
    ? `${p.distance_to_waypoint_m.toFixed(1)} m to it` : "--";
  el.textContent = `to waypoint ${p.waypoint_index} (${p.waypoint_index + 1} of ${p.waypoints_total}) · ${toGo} · ` +
    `${Number.isFinite(r.left_m) ? r.left_m.toFixed(0) : "--"} m left · ETA ${etaText(eta)} · ${pct} done`;
}
