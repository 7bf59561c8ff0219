// Manual flight: keyboard (WASD / arrows, R up, F down) or a gamepad, sent as the pilot's
// `manual` RPC at about 10 Hz while any input is held (the pilot goes neutral 0.5 s after the
// last one), plus one neutral command on release. Only in MANUAL mode.

import { rpc } from "./api.js";

const PERIOD_MS = 100;
const DEADZONE = 0.12;
const KEYS = {
  KeyW: ["surge", 1], ArrowUp: ["surge", 1], KeyS: ["surge", -1], ArrowDown: ["surge", -1],
  KeyD: ["yaw", 1], ArrowRight: ["yaw", 1], KeyA: ["yaw", -1], ArrowLeft: ["yaw", -1],
  KeyF: ["heave", 1], KeyR: ["heave", -1], // heave positive = down, like `vertical`
};

const dz = (v) => (Math.abs(v) < DEADZONE ? 0 : Math.max(-1, Math.min(1, v)));

export class ManualFlight {
  constructor(isManual, vehicle, show) {
    this.isManual = isManual; // () => pilot mode is manual
    this.vehicle = vehicle;
    this.show = show; // (text) => void
    this.held = new Set();
    this.wasActive = false;
    this.busy = false;
    const typing = (e) => e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement;
    window.addEventListener("keydown", (e) => {
      if (!KEYS[e.code] || typing(e) || !this.isManual()) return;
      e.preventDefault();
      this.held.add(e.code);
    });
    window.addEventListener("keyup", (e) => this.held.delete(e.code));
    window.addEventListener("blur", () => this.held.clear());
    setInterval(() => this.tick(), PERIOD_MS);
  }

  command() {
    const cmd = { surge: 0, yaw: 0, heave: 0 };
    for (const code of this.held) { const [axis, v] = KEYS[code]; cmd[axis] = Math.max(-1, Math.min(1, cmd[axis] + v)); }
    const pads = navigator.getGamepads ? navigator.getGamepads() : [];
    for (const pad of pads) {
      if (!pad) continue;
      const ax = pad.axes;
      // left stick: surge (up = forward) and yaw; right stick vertical: heave (down = dive)
      if (ax.length >= 2) { cmd.surge ||= dz(-ax[1]); cmd.yaw ||= dz(ax[0]); }
      if (ax.length >= 4) { cmd.heave ||= dz(ax[3]); if (!cmd.yaw) cmd.yaw = dz(ax[2]); }
    }
    return cmd;
  }

  async tick() {
    if (this.busy) return; // never queue commands behind a slow reply
    const cmd = this.command();
    const active = this.isManual() && (cmd.surge || cmd.yaw || cmd.heave);
    if (!active && !this.wasActive) return;
    this.wasActive = !!active;
    const send = active ? cmd : { surge: 0, yaw: 0, heave: 0 };
    this.show(`surge ${send.surge.toFixed(2)} yaw ${send.yaw.toFixed(2)} heave ${send.heave.toFixed(2)}`);
    this.busy = true;
    try {
      await rpc("pilot", "manual", send, { vehicle: this.vehicle(), quiet: true });
    } catch {
      this.held.clear(); // refused (not logged in, not manual): stop trying until pressed again
      this.wasActive = false;
    } finally { this.busy = false; }
  }
}
