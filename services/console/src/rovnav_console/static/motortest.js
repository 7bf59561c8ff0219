// Motor test panel (operator only): the pilot's motor_test RPC, one thruster alone, and what it
// did: the bytes the gateway wrote (gateway/thrusters) and, on the simulator, the force and the
// motion (sim/truth). The same RPC as `rovnav thrusters test` (docs/api.md).

import { rpc } from "./api.js";

const DEG = 180 / Math.PI;
const f = (v, d = 2) => (Number.isFinite(v) ? (v >= 0 ? "+" : "") + v.toFixed(d) : "--");

// What a positive-force test should do (port forward turns clockwise, as the CLI says).
export function expectedMotion(thruster, thrust) {
  if (thruster === "vertical") return thrust > 0 ? "down" : "up";
  const clockwise = (thruster === "port") === (thrust > 0);
  return `${clockwise ? "clockwise" : "anticlockwise"} and ${thrust > 0 ? "forward" : "backward"}`;
}

function observedMotion(thruster, dr, du, dw) {
  if (thruster === "vertical") return Math.abs(dw) < 0.02 ? "none" : dw > 0 ? "down" : "up";
  if (Math.abs(dr) < 2 / DEG) return "none";
  return (dr > 0 ? "clockwise" : "anticlockwise") + (Math.abs(du) < 0.02 ? "" : du > 0 ? " and forward" : " and backward");
}

export class MotorTestPanel {
  constructor(root, vehicle) {
    this.root = root;
    this.vehicle = vehicle;
    this.out = root.querySelector("#mt-result");
    this.run = null; // {id, thruster, thrust, bytes, force, before, end}
    this.lastTruth = null;
    root.querySelector("#mt-form").addEventListener("submit", (e) => { e.preventDefault(); this.start(); });
  }

  async start() {
    const thruster = this.root.querySelector("#mt-thruster").value;
    const thrust = Number(this.root.querySelector("#mt-thrust").value);
    const seconds = Number(this.root.querySelector("#mt-seconds").value);
    const before = this.lastTruth; // the baseline: taken before the thruster can start
    try {
      const r = await rpc("pilot", "motor_test", { thruster, thrust, seconds },
        { vehicle: this.vehicle(), label: "motor test", quiet: true });
      this.run = { id: r.motor_test.id, thruster, thrust, bytes: "", force: null, before, end: null };
      this.show(`running: ${thruster} ${f(thrust)} for ${seconds} s`, "");
    } catch (err) {
      this.show(`refused: ${err.message}`, "error");
    }
  }

  onSample(topic, d) {
    if (topic === "sim/truth") this.lastTruth = d;
    const run = this.run;
    if (!run) return;
    if (topic === "gateway/thrusters" && d.reason === "demand" && Math.abs(d[run.thruster] || 0) > 0) {
      run.bytes = (d.raw || "").match(/../g)?.join(" ") || "";
      run.force = d;
    } else if (topic === "sim/truth" && Math.abs(d.thrusters?.[run.thruster] || 0) > 0) {
      run.end = d;
    } else if (topic === "pilot/status") {
      const t = d.motor_test || d.extra?.motor_test;
      if (t && t.id === run.id && t.outcome) { this.finish(t.outcome); }
    }
  }

  finish(outcome) {
    const run = this.run;
    this.run = null;
    const lines = [`${run.thruster} ${f(run.thrust)}: ${outcome}`,
      `bytes written: ${run.bytes || "(none seen)"}`];
    if (run.force) lines.push(`gateway force: port ${f(run.force.port)} starboard ${f(run.force.starboard)} vertical ${f(run.force.vertical)}`);
    const want = expectedMotion(run.thruster, run.thrust);
    lines.push(`expected: ${want}`);
    let kind = outcome === "done" ? "ok" : "error";
    if (run.end && run.before) {
      const e = run.end, b = run.before;
      const dr = e.r_rad_s - b.r_rad_s, du = e.u_m_s - b.u_m_s, dw = e.w_m_s - b.w_m_s;
      const seen = observedMotion(run.thruster, dr, du, dw);
      const n = e.thrust_n || {};
      lines.push(`simulator force: port ${f(n.port)} N, starboard ${f(n.starboard)} N, vertical ${f(n.vertical)} N`);
      lines.push(`simulator motion: yaw rate ${f(dr * DEG, 1)} °/s, speed ${f(du)} m/s, heave ${f(dw)} m/s: ` +
        `${seen} (${seen === want ? "as expected" : "NOT as expected"})`);
      if (seen !== want) kind = "error";
    }
    this.show(lines.join("\n"), kind);
  }

  show(text, kind) {
    this.out.textContent = text;
    this.out.className = kind;
  }
}
