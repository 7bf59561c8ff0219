// The console page: one WebSocket for samples, liveliness and video; views update from it.

import { login, logout, notice, postJson, rpc } from "./api.js";
import { drawAttitude, drawCompass, drawDepth } from "./gauges.js";
import { bindForms } from "./forms.js";
import { ManualFlight } from "./manual.js";
import { NavMap } from "./map.js";
import { MissionEditor } from "./mission.js";
import { TrackerPanel } from "./tracker.js";
import { MotorTestPanel } from "./motortest.js";
import { ControlPanel } from "./control.js";
import { RecordingPanel } from "./recording.js";
import { renderProgress } from "./progress.js";
import { PositionFix } from "./uncertainty.js";
import { startOps } from "./ops.js";
import { headingText } from "./heading.js";

const $ = (id) => document.getElementById(id);
const DEG = 180 / Math.PI;
const SERVICES = ["sim", "gateway", "estimator", "pilot", "video", "console", "recorder", "tracker"];
const OPTIONAL = new Set(["recorder", "tracker", "dvl", "usbl", "mavlink"]); // absent is no fault

const state = {
  vehicle: null, vehicles: [], alive: {}, latest: {}, rxAt: {}, authenticated: false,
  ws: null, videoFrames: 0, videoErrors: 0, videoUrl: null,
};
const vehicle = () => state.vehicle;

const map = new NavMap($("map"), (x, y) => { if (!fix.takeClick(x, y)) editor.prompt(x, y); });
const fix = new PositionFix(map, vehicle);
const tracker = new TrackerPanel($("tracker-panel"));
const editor = new MissionEditor(map, vehicle);
editor.origin = () => {  // the vehicle origin on estimator/state (null without one: NaN -> null)
  const s = state.latest["estimator/state"] || {};
  return s.origin_lat_deg == null ? null : { lat_deg: s.origin_lat_deg, lon_deg: s.origin_lon_deg };
};
new ManualFlight(() => state.latest["pilot/status"]?.mode === "manual", vehicle,
  (text) => { $("manual-out").textContent = text; });
bindForms(vehicle);
const motorTest = new MotorTestPanel($("motor-test"), vehicle);
const control = new ControlPanel();
new RecordingPanel(vehicle, () => (state.alive[state.vehicle] || []).includes("recorder"), () => state.authenticated);
async function whoAmI() {
  const info = await (await fetch("/api/info", { credentials: "same-origin" })).json();
  control.setSession(info.session);
  return info;
}
const ops = startOps(state, map);

// --- WebSocket ---------------------------------------------------------------------------
function connect() {
  const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
  ws.binaryType = "arraybuffer";
  state.ws = ws;
  ws.onopen = () => { if (state.vehicle) send({ type: "select", vehicle: state.vehicle }); };
  ws.onmessage = (ev) => (typeof ev.data === "string" ? onText(JSON.parse(ev.data)) : onVideo(ev.data));
  ws.onclose = () => { state.ws = null; setTimeout(connect, 1000); };
}
function send(msg) { if (state.ws && state.ws.readyState === WebSocket.OPEN) state.ws.send(JSON.stringify(msg)); }

function onText(msg) {
  if (msg.type === "hello" || msg.type === "alive") {
    state.alive = msg.alive || {};
    state.router = msg.router; // {connected}: the console's own link to the Zenoh router
    state.vehicles = msg.vehicles || [];
    if (!state.vehicle) state.vehicle = msg.vehicle;
    renderVehicles();
    renderHealth();
    return;
  }
  if (msg.type === "control") { control.onEvent(msg); return; }
  if (msg.type !== "sample" || msg.vehicle !== state.vehicle) return;
  state.latest[msg.topic] = msg.data;
  state.rxAt[msg.topic] = performance.now();
  const d = msg.data;
  motorTest.onSample(msg.topic, d);
  ops.onSample(msg.topic, d);
  if (msg.topic === "estimator/state") onState(d);
  else if (msg.topic === "sim/truth") map.setTruth({ x: d.x_m, y: d.y_m, yaw: d.yaw_rad });
  else if (msg.topic === "tracker/position") {
    if (d.valid) map.setTracked({ x: d.x_m, y: d.y_m, sigma: d.sigma_m });
    tracker.onPosition(d);
  }
  else if (msg.topic === "pilot/status") onPilot(d);
  else if (msg.topic === "gateway/navmodule_ack") {
    notice(`nav module ${d.command}: ${d.result} (value ${d.value})`, d.accepted ? "ok" : "error");
  }
}

function onState(s) {
  map.setEstimate({ x: s.x_m, y: s.y_m, yaw: s.yaw_rad, sigma: s.position_sigma_m });
  $("nav-info").textContent = `x ${fmt(s.x_m)} m N, y ${fmt(s.y_m)} m E, z ${fmt(s.z_m)} m, ` +
    `heading ${headingText(s.yaw_rad)}, σ ${fmt(s.position_sigma_m)} m` +
    (s.calibrated ? "" : " (not calibrated)");
  dirtyGauges = true;
}

function onPilot(p) {
  map.waypointIndex = p.waypoint_index;
  map.dirty = true;
  const pill = $("mode-pill");
  pill.textContent = `${(p.mode || "?").toUpperCase()} ${p.mission_name ? `· ${p.mission_name} ${p.waypoint_index}/${p.waypoints_total}` : ""}` +
    (p.mission_complete ? " done" : "") + (p.state_stale ? " · STATE STALE" : "");
  pill.className = `pill ${p.state_stale ? "bad" : "ok"}`;
  pill.title = p.reason || "";
  for (const b of document.querySelectorAll("button[data-mode]")) b.classList.toggle("active", b.dataset.mode === p.mode);
  const armed = $("armed-state");
  armed.textContent = p.armed ? "ARMED" : "disarmed";
  armed.className = p.armed ? "armed" : "dim";
  armed.title = p.arming_reason || "";
  if (map.mission.length !== p.waypoints_total) editor.loadCurrent(true);
  renderProgress(p, state.latest["estimator/state"], map.mission);
  dirtyGauges = true;
}

function onVideo(buf) {
  const n = new DataView(buf).getUint32(0);
  const head = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const ack = () => send({ type: "ack", vehicle: head.vehicle, topic: head.topic });
  if (head.vehicle !== state.vehicle) { ack(); return; }
  const url = URL.createObjectURL(new Blob([new Uint8Array(buf, 4 + n)], { type: "image/jpeg" }));
  if (head.camera === "overhead") { onOverhead(head, url, ack); return; }
  const img = $("video");
  img.onload = () => {
    if (state.videoUrl && state.videoUrl !== url) URL.revokeObjectURL(state.videoUrl);
    state.videoUrl = url;
    state.videoFrames += 1;
    img.dataset.frames = String(state.videoFrames);
    $("video-info").textContent = `${head.camera} ${head.width}×${head.height} #${head.seq}`;
    ack(); // the next frame may come: one in flight
  };
  img.onerror = () => { // an undecodable frame is skipped (the last good one stays up)
    URL.revokeObjectURL(url);
    state.videoErrors += 1;
    img.dataset.errors = String(state.videoErrors);
    ack();
  };
  img.src = url;
}

// The tracker's annotated overhead view: its own picture, so the front camera stays up.
function onOverhead(head, url, ack) {
  const img = $("overhead");
  img.onload = () => {
    if (img.dataset.url) URL.revokeObjectURL(img.dataset.url);
    img.dataset.url = url;
    img.dataset.frames = String(Number(img.dataset.frames || 0) + 1);
    $("overhead-info").textContent = `${head.width}×${head.height} #${head.seq}`;
    $("tracker-panel").hidden = false;
    ack();
  };
  img.onerror = () => { URL.revokeObjectURL(url); ack(); };
  img.src = url;
}

// --- views -------------------------------------------------------------------------------
const fmt = (v, digits = 2) => (Number.isFinite(v) ? v.toFixed(digits) : "--");
let dirtyGauges = true;

function renderVehicles() {
  const sel = $("vehicle");
  const list = [...new Set([...(state.vehicles || []), state.vehicle].filter(Boolean))].sort();
  if (sel.options.length !== list.length || [...sel.options].some((o, i) => o.value !== list[i])) {
    sel.replaceChildren(...list.map((v) => new Option(v, v, false, v === state.vehicle)));
  }
}
$("vehicle").addEventListener("change", (e) => {
  state.vehicle = e.target.value;
  state.latest = {}; state.rxAt = {};
  map.clearTrail(); map.est = null; map.truth = null; map.tracked = null; map.mission = [];
  tracker.reset();
  ops.clear();
  send({ type: "select", vehicle: state.vehicle });
  editor.loadCurrent(true);
  renderHealth();
});

function ageText(topic) {
  const at = state.rxAt[topic];
  return at === undefined ? "never" : `${((performance.now() - at) / 1000).toFixed(1)} s ago`;
}

function renderHealth() {
  const alive = new Set(state.alive[state.vehicle] || []);
  const routerLost = state.router?.connected === false; // then nobody is known, not "absent"
  const rows = [...new Set([...SERVICES, ...alive])].map((s) => (alive.has(s) || !OPTIONAL.has(s)
    ? `<tr><td>${s}</td><td class="${alive.has(s) ? "alive" : "dead"}">${alive.has(s) ? "alive" : routerLost ? "unknown: router lost" : "absent"}</td></tr>`
    : `<tr><td>${s}</td><td class="optional">${routerLost ? "unknown: router lost" : "not running (optional)"}</td></tr>`));
  const icb = state.latest["gateway/icb"], nav = state.latest["gateway/navmodule"];
  const vs = state.latest["video/status"], st = state.latest["pilot/status"];
  const flag = (ok, yes, no) => `<td class="${ok ? "alive" : "dead"}">${ok ? yes : no}</td>`;
  const cmdAge = icb?.command_age_s, behind = Number.isFinite(cmdAge) && cmdAge > 0.5;
  const ageWords = Number.isFinite(cmdAge) ? `command ${cmdAge.toFixed(2)} s old` : "no command acknowledged";
  rows.push(`<tr><td>ICB RS-232 link</td>${icb ? flag(icb.link_ok && !behind, `ok, ${ageWords}`,
    icb.link_ok ? `BEHIND: ${ageWords}` : "DOWN") : "<td>--</td>"}</tr>`);
  rows.push(`<tr><td>nav module compass</td>${nav ? flag(nav.compass_valid, "ok", "no data") : "<td>--</td>"}</tr>`);
  rows.push(`<tr><td>pilot state input</td>${st ? flag(!st.state_stale, "fresh", "STALE") : "<td>--</td>"}</tr>`);
  rows.push(`<tr><td>camera</td>${vs ? flag(vs.online, `${fmt(vs.fps, 1)} fps`, vs.error || "offline") : "<td>--</td>"}</tr>`);
  $("health").innerHTML = rows.join("");
  $("counters").textContent = nav
    ? `nav module: dropped ${nav.triplets_dropped ?? "--"}, corrupt ${nav.frames_corrupt ?? "--"}, orphaned ${nav.frames_orphaned ?? "--"} · ` +
      `state ${ageText("estimator/state")}` +
      (icb ? ` · ICB ${fmt(icb.exchange_rate_hz, 1)} Hz, bad replies ${icb.bad_replies ?? "--"}, timeouts ${icb.timeouts ?? "--"}` : "")
    : `state ${ageText("estimator/state")}`;
}

function renderLink() {
  const pill = $("link");
  const open = state.ws && state.ws.readyState === WebSocket.OPEN;
  const fresh = Object.values(state.rxAt).some((t) => performance.now() - t < 2000);
  pill.textContent = !open ? "offline" : fresh ? "live" : "no data";
  pill.className = `pill ${open && fresh ? "ok" : "bad"}`;
}

function frame() {
  if (dirtyGauges) {
    dirtyGauges = false;
    const s = state.latest["estimator/state"] || {}, p = state.latest["pilot/status"] || {};
    drawDepth($("depth"), s.z_m, p.depth_setpoint_m);
    drawAttitude($("attitude"), s.roll_rad, s.pitch_rad);
    drawCompass($("compass"), s.yaw_rad, p.mode === "auto" ? p.yaw_setpoint_rad : NaN);
  }
  requestAnimationFrame(frame);
}

// --- controls ----------------------------------------------------------------------------
const act = (id, fn) => $(id).addEventListener("click", () => fn().catch(() => {}));
act("btn-check", async () => {
  const r = await rpc("gateway", "status", null, { vehicle: vehicle(), quiet: true });
  notice(`gateway: CAN ${JSON.stringify(r.can)} ICB ${JSON.stringify(r.icb)}`, "ok");
});
act("btn-calibrate", async () => {
  const r = await rpc("estimator", "calibrate", { duration_s: 2.0, reset_position: true },
    { vehicle: vehicle(), quiet: true, timeoutS: 10 });
  notice(`calibrated on ${r.samples} samples: surface ${fmt(r.surface_pa, 0)} Pa, ` +
    `roll ${fmt(r.roll_rad * DEG, 1)}°, pitch ${fmt(r.pitch_rad * DEG, 1)}°, heading ${headingText(r.yaw_rad, 1)}`, "ok");
  map.clearTrail();
});
act("btn-est-start", () => rpc("estimator", "run", { running: true }, { vehicle: vehicle(), label: "start estimator" }));
act("btn-est-stop", () => rpc("estimator", "run", { running: false }, { vehicle: vehicle(), label: "stop estimator" }));
act("btn-reset-nav", async () => {
  if (!window.confirm("Reset the navigation module?")) return;
  const r = await rpc("gateway", "navmodule", { command: "reset" }, { vehicle: vehicle(), quiet: true });
  notice(`nav module reset: ${r.result}`, "ok");
});
for (const b of document.querySelectorAll("button[data-mode]")) {
  b.addEventListener("click", () => rpc("pilot", "mode", { mode: b.dataset.mode },
    { vehicle: vehicle(), label: `mode ${b.dataset.mode}` }).catch(() => {}));
}
act("btn-arm", () => rpc("pilot", "arm", {}, { vehicle: vehicle(), label: "arm" }));
act("btn-disarm", () => rpc("pilot", "disarm", {}, { vehicle: vehicle(), label: "disarm" }));
// While logged in, this page says "an operator is here" once a second: the pilot disarms when
// it stops (page closed, browser or network gone), as ArduSub on a lost GCS heartbeat.
setInterval(() => {
  if (state.authenticated) postJson("/api/heartbeat", { vehicle: vehicle() }).catch(() => {});
}, 1000);
$("follow").addEventListener("change", (e) => { map.follow = e.target.checked; });
$("btn-fit").addEventListener("click", () => map.fit());
$("btn-trail-clear").addEventListener("click", () => map.clearTrail());

// --- login -------------------------------------------------------------------------------
function renderLogin() {
  $("login-form").hidden = state.authenticated;
  $("operator").hidden = !state.authenticated;
  $("motor-test").hidden = !state.authenticated; // commands are the operator's
}
$("login-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  state.authenticated = await login($("password").value);
  $("password").value = "";
  renderLogin();
  if (state.authenticated) await whoAmI().catch(() => {});
});
$("logout").addEventListener("click", async () => {
  await logout(); state.authenticated = false; control.setSession(null); renderLogin();
});

async function start() {
  try {
    const info = await whoAmI();
    state.authenticated = !!info.authenticated;
    state.vehicle = info.vehicle;
  } catch { notice("console unreachable", "error"); }
  renderLogin();
  renderVehicles();
  connect();
  editor.loadCurrent(true);
  setInterval(() => { renderLink(); renderHealth(); }, 500);
  requestAnimationFrame(frame);
}
start();
