// Recording: start and stop the recorder service from the console (operator only), with the
// file name and its size. The recorder is optional: when it is not running the panel says so
// plainly and offers nothing to press.

import { rpc } from "./api.js";

const $ = (id) => document.getElementById(id);

export function sizeText(bytes) {
  if (!Number.isFinite(bytes)) return "--";
  if (bytes < 1024) return `${bytes} B`;
  if (bytes < 1024 * 1024) return `${(bytes / 1024).toFixed(1)} KiB`;
  if (bytes < 1024 ** 3) return `${(bytes / 1024 / 1024).toFixed(1)} MiB`;
  return `${(bytes / 1024 ** 3).toFixed(2)} GiB`;
}

export class RecordingPanel {
  // vehicle(): the vehicle shown; alive(): is the recorder's token up; operator(): logged in
  constructor(vehicle, alive, operator) {
    this.vehicle = vehicle;
    this.alive = alive;
    this.operator = operator;
    this.status = null;
    this.busy = false;
    $("btn-rec-start").addEventListener("click", () => this.set(true));
    $("btn-rec-stop").addEventListener("click", () => this.set(false));
    setInterval(() => this.poll(), 2000);
    setTimeout(() => this.poll(), 500); // the first liveliness tokens come with the hello
  }

  async poll() {
    if (!this.alive() || this.busy) { this.render(); return; }
    try {
      this.status = await rpc("recorder", "recording", null, { vehicle: this.vehicle(), quiet: true, label: "recorder" });
    } catch { this.status = null; }
    this.render();
  }

  async set(on) {
    this.busy = true;
    try {
      this.status = await rpc("recorder", "recording", { recording: on },
        { vehicle: this.vehicle(), label: on ? "start recording" : "stop recording" });
    } catch { /* shown by rpc() */ } finally { this.busy = false; }
    this.render();
  }

  render() {
    const el = $("rec-status");
    const alive = this.alive();
    const s = alive ? this.status : null;
    if (!alive) {
      el.textContent = "recorder not running (optional: start it with rovnav up --record FILE)";
      el.className = "dim";
    } else if (!s) {
      el.textContent = "recorder running";
      el.className = "dim";
    } else if (s.recording) {
      el.textContent = `● recording ${s.file} (${sizeText(s.size_bytes)})`;
      el.className = "recording";
    } else {
      el.textContent = s.file ? `stopped: ${s.file} (${sizeText(s.size_bytes)})` : "not recording";
      el.className = "dim";
    }
    el.dataset.state = !alive ? "absent" : s ? (s.recording ? "recording" : "stopped") : "unknown";
    const can = alive && this.operator();
    $("btn-rec-start").hidden = !can || !!(s && s.recording);
    $("btn-rec-stop").hidden = !can || !(s && s.recording);
  }
}
