// Command vs reality: per thruster, what the pilot demands (pilot/thrusters), what the gateway
// wrote on the ICB link (gateway/thrusters) and, on the simulator, what the ICB applied
// (sim/truth thrusters), with the age of the command the ICB last acknowledged
// (gateway/icb command_age_s). A gateway that falls behind shows as written != demanded or as
// an old command age, not as a quiet "ok".

import { ageS, ICB_COMMAND_AGE_MAX_S } from "./freshness.js";

const THRUSTERS = ["port", "starboard", "vertical"];
const STALE_S = 1.0;
const MISMATCH = 0.05; // normalized force
const MISMATCH_MS = 500; // as long as the ICB may lag (ICB_COMMAND_AGE_MAX_S)
const f2 = (v) => (Number.isFinite(v) ? (v >= 0 ? "+" : "") + v.toFixed(2) : "--");

export class ThrustPanel {
  constructor(anchor, latest, rxAt) {
    this.latest = latest; this.rxAt = rxAt;
    this.offSince = {}; // "port/written" -> ms since written has differed from the demand
    const panel = document.createElement("div");
    panel.className = "panel";
    panel.id = "thrust-panel";
    panel.innerHTML = `<h2>Command vs reality <span class="dim">normalized force, + forward / down</span></h2>
      <table id="thrust"><thead><tr><th></th><th>demanded</th><th>written</th><th>applied (sim)</th></tr></thead>
      <tbody></tbody></table><div id="icb-age" class="dim"></div>`;
    anchor.after(panel);
    this.body = panel.querySelector("tbody");
    this.age = panel.querySelector("#icb-age");
    this.body.innerHTML = THRUSTERS.map((k) => `<tr data-thruster="${k}"><td>${k}</td>` +
      "<td data-col=\"demand\"></td><td data-col=\"written\"></td><td data-col=\"applied\"></td></tr>").join("");
  }

  cell(name, col) { return this.body.querySelector(`tr[data-thruster=${name}] td[data-col=${col}]`); }

  render() {
    const now = performance.now();
    const src = {
      demand: [this.latest("pilot/thrusters"), ageS(this.rxAt(), "pilot/thrusters", now)],
      written: [this.latest("gateway/thrusters"), ageS(this.rxAt(), "gateway/thrusters", now)],
      applied: [this.latest("sim/truth")?.thrusters, ageS(this.rxAt(), "sim/truth", now)],
    };
    for (const k of THRUSTERS) {
      const demand = src.demand[0]?.[k];
      for (const [col, [d, age]] of Object.entries(src)) {
        const td = this.cell(k, col), v = d?.[k];
        td.textContent = d === undefined ? "--" : f2(v);
        td.classList.toggle("stale", age > STALE_S);
        // a written or applied force far from the demand is what the operator must see; the
        // samples arrive at a few Hz each, so a changing demand differs for a moment: only a
        // difference that lasts is marked
        const off = col !== "demand" && Number.isFinite(v) && Number.isFinite(demand) &&
          Math.abs(v - demand) > MISMATCH && age <= STALE_S;
        const key = `${k}/${col}`;
        if (!off) delete this.offSince[key];
        else this.offSince[key] ??= now;
        td.classList.toggle("mismatch", off && now - this.offSince[key] >= MISMATCH_MS);
      }
    }
    const w = src.written[0];
    const icb = this.latest("gateway/icb");
    const age = icb?.command_age_s;
    const parts = [];
    const armed = this.latest("pilot/status")?.armed; // pilots with arming say so; others do not
    if (typeof armed === "boolean") parts.push(armed ? "pilot ARMED" : "pilot disarmed");
    if (w) parts.push(`gateway: ${w.reason || "?"}${Number.isFinite(w.demand_age_s) ? `, demand ${w.demand_age_s.toFixed(2)} s old when written` : ""}`);
    parts.push(Number.isFinite(age) ? `ICB acted on a command ${age.toFixed(2)} s old` : "ICB has acknowledged no command yet");
    this.age.textContent = parts.join(" · ");
    this.age.className = Number.isFinite(age) && age > ICB_COMMAND_AGE_MAX_S ? "bad" : "dim";
  }
}
