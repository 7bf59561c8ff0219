// STOP: a large button always in view, also on Space and Esc (not while typing in a field).
// It sends a neutral manual command, IDLE (the pilot then demands neutral) and pilot/disarm
// (tolerated where the pilot has no arming), all at once. It says STOPPED only when the
// gateway's own report of what it wrote on the ICB link, received after the press, is neutral.

import { notice, rpc } from "./api.js";

const CONFIRM_TIMEOUT_MS = 2000;
const NEUTRAL = { surge: 0, yaw: 0, heave: 0 };

const isTyping = (el) => el instanceof HTMLInputElement || el instanceof HTMLTextAreaElement ||
  el instanceof HTMLSelectElement || (el instanceof HTMLElement && el.isContentEditable);

const isNeutral = (w) => w && ["port", "starboard", "vertical"].every((k) => Math.abs(Number(w[k])) < 1e-6);

export class StopControl {
  // latest(topic) -> sample, rxAt(topic) -> ms; vehicle() -> id
  constructor(latest, rxAt, vehicle) {
    this.latest = latest; this.rxAt = rxAt; this.vehicle = vehicle;
    this.pressedAt = null; this.outcome = null;
    const dock = document.createElement("div");
    dock.id = "stop-dock";
    dock.innerHTML = `<button id="btn-stop" type="button" title="neutral thrusters, IDLE, disarm (Space or Esc)">STOP</button>
      <div id="stop-status" role="status" aria-live="assertive" hidden></div>`;
    document.body.append(dock);
    this.button = dock.querySelector("#btn-stop");
    this.status = dock.querySelector("#stop-status");
    this.button.addEventListener("click", () => this.stop("button"));
    window.addEventListener("keydown", (e) => {
      if ((e.code !== "Space" && e.code !== "Escape") || isTyping(e.target) || e.repeat) return;
      e.preventDefault(); // Space must not also click a focused button or scroll
      this.stop(e.code === "Space" ? "Space" : "Esc");
    }, true);
    setInterval(() => this.tick(), 100);
  }

  show(text, kind) {
    this.status.hidden = false;
    this.status.textContent = text;
    this.status.className = kind;
  }

  async stop(source) {
    this.pressedAt = performance.now();
    this.outcome = "pending";
    this.sent = "";
    this.modeOk = false; // STOPPED only once the pilot took IDLE and the gateway wrote neutral
    this.show(`STOP (${source}) sent: waiting for the gateway to write neutral`, "pending");
    const opts = { vehicle: this.vehicle(), quiet: true, silent: true };
    const [manual, mode, disarm] = await Promise.allSettled([
      rpc("pilot", "manual", NEUTRAL, opts),
      rpc("pilot", "mode", { mode: "idle" }, opts),
      rpc("pilot", "disarm", {}, { ...opts, timeoutS: 1 }),
    ]);
    this.modeOk = mode.status === "fulfilled";
    const words = [];
    words.push(mode.status === "fulfilled" ? "pilot IDLE" : `IDLE REFUSED: ${mode.reason.message}`);
    if (manual.status === "rejected" && mode.status === "fulfilled") words.push(`neutral refused: ${manual.reason.message}`);
    if (disarm.status === "fulfilled") words.push("disarmed");
    else if (/no reply|not found/i.test(disarm.reason.message)) words.push("no arming on this pilot (disarm not served)");
    else if (mode.status === "fulfilled") words.push(`DISARM REFUSED: ${disarm.reason.message}`);
    this.sent = words.join(", ");
    notice(`STOP: ${this.sent}`, mode.status === "fulfilled" ? "ok" : "error");
    if (this.outcome === "confirmed") this.show(`${this.confirmed} (${this.sent})`, "ok");
    if (mode.status === "rejected" && this.outcome === "pending") {
      this.outcome = "refused";
      this.show(`STOP NOT DONE: ${this.sent}`, "bad");
    }
  }

  tick() {
    if (this.outcome !== "pending" && this.outcome !== "late") return;
    const w = this.latest("gateway/thrusters"), at = this.rxAt("gateway/thrusters");
    const afterMs = at === undefined ? -1 : at - this.pressedAt;
    const sent = this.sent ? ` (${this.sent})` : "";
    if (this.modeOk && w && afterMs > 0 && isNeutral(w)) {
      this.outcome = "confirmed";
      const bytes = (w.raw || "").match(/../g)?.join(" ") || "";
      this.confirmed = `STOPPED: the gateway wrote neutral ${bytes} (${w.reason || "?"}) ${(afterMs / 1000).toFixed(1)} s after STOP`;
      this.show(`${this.confirmed}${sent}`, "ok");
      return;
    }
    const waited = performance.now() - this.pressedAt;
    if (waited > CONFIRM_TIMEOUT_MS) {
      this.outcome = "late";
      const last = w && afterMs > 0
        ? `it still writes port ${Number(w.port).toFixed(2)}, starboard ${Number(w.starboard).toFixed(2)}, vertical ${Number(w.vertical).toFixed(2)}`
        : "no report from the gateway since";
      this.show(`STOP NOT CONFIRMED after ${(waited / 1000).toFixed(1)} s: ${last}${sent}`, "bad");
    }
  }
}
