// The Kalman-parameter (estimator `params`) and controller-gain (pilot `gains`) forms: read the
// current values, send the fields that are filled in, show the reply (or its error) verbatim.

import { notice, number, numbers, rpc } from "./api.js";

const $ = (id) => document.getElementById(id);
const GAINS = ["yaw_kp", "yaw_ki", "depth_kp", "depth_ki", "surge", "yaw_gate_deg", "integral_limit",
  "los_lookahead_m", "ilos_kappa", "los_turn_radius_m", "los_min_speed_m_s", "los_surge_max"];
const GAIN_CHOICES = ["guidance"]; // <select>s: sent as their string value
const PARAMS = ["q_diag", "r_diag", "bias_time_constant_s", "surge_speed_m_s", "position_sigma_growth"];
// allowed lengths (the estimator's params.py); every list field must be here, or it is read back
// as "a, b" and sent as one number, which the estimator refuses
const LISTS = { q_diag: [1, 6], r_diag: [3], position_sigma_growth: [2] };

function fill(prefix, values) {
  for (const [k, v] of Object.entries(values || {})) {
    const input = $(`${prefix}-${k}`);
    if (!input) continue;
    input.value = Array.isArray(v) ? v.join(", ") : String(v);
    input.classList.remove("invalid");
  }
}

function collectGains() {
  const req = {};
  for (const k of GAINS) { const v = number($(`g-${k}`), k); if (v !== undefined) req[k] = v; }
  for (const k of GAIN_CHOICES) { const v = $(`g-${k}`).value; if (v) req[k] = v; }
  return req;
}

function collectParams() {
  const req = {};
  for (const k of PARAMS) {
    const input = $(`p-${k}`);
    if (LISTS[k]) {
      const v = numbers(input, k);
      if (v === undefined) continue;
      if (!LISTS[k].includes(v.length)) {
        input.classList.add("invalid");
        throw new Error(`${k}: give ${LISTS[k].join(" or ")} numbers, got ${v.length}`);
      }
      req[k] = v.length === 1 ? v[0] : v;
    } else {
      const v = number(input, k);
      if (v !== undefined) req[k] = v;
    }
  }
  return req;
}

async function submit(service, name, collect, prefix, key, vehicle) {
  let req;
  try { req = collect(); } catch (err) { notice(err.message, "error"); return; }
  if (!Object.keys(req).length) { notice(`${name}: fill in at least one field`, "error"); return; }
  try {
    const reply = await rpc(service, name, req, { vehicle: vehicle(), quiet: true });
    fill(prefix, reply[key]);
    notice(`${service} ${name} applied: ${JSON.stringify(reply[key])}`, "ok");
  } catch { /* shown by rpc() */ }
}

async function read(service, name, prefix, key, vehicle, quiet) {
  try {
    const reply = await rpc(service, name, null, { vehicle: vehicle(), quiet: true });
    fill(prefix, reply[key]);
    if (!quiet) notice(`${service} ${name} read`, "ok");
  } catch { /* shown */ }
}

export function bindForms(vehicle) {
  $("gains-form").addEventListener("submit", (e) => {
    e.preventDefault(); submit("pilot", "gains", collectGains, "g", "gains", vehicle);
  });
  $("params-form").addEventListener("submit", (e) => {
    e.preventDefault(); submit("estimator", "params", collectParams, "p", "params", vehicle);
  });
  $("btn-gains-read").addEventListener("click", () => read("pilot", "gains", "g", "gains", vehicle, false));
  $("btn-params-read").addEventListener("click", () => read("estimator", "params", "p", "params", vehicle, false));
  // Fill the forms once at start; quietly, as the services may not be up yet.
  setTimeout(() => {
    read("pilot", "gains", "g", "gains", vehicle, true);
    read("estimator", "params", "p", "params", vehicle, true);
  }, 300);
}
