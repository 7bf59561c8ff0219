// The overhead-camera tracker's panel (thesis App. C): the annotated overhead view (markers,
// search window, target), the tracked position, and the calibration with its reprojection
// error (asked of the tracker's `calibration` RPC when the tracker comes alive).
import { rpc } from "./api.js";

const fmt = (v, digits = 2) => (Number.isFinite(v) ? v.toFixed(digits) : "--");

export class TrackerPanel {
  constructor(root) {
    this.root = root;
    this.calibration = null;
    this._asking = false;
  }

  $(id) { return this.root.querySelector(`#${id}`); }

  onPosition(d) {
    this.root.hidden = false;
    this.$("tracker-info").textContent = d.valid
      ? `x ${fmt(d.x_m)} m N, y ${fmt(d.y_m)} m E, σ ${fmt(d.sigma_m * 100, 1)} cm, ` +
        `confidence ${fmt(d.confidence)} (pixel ${fmt(d.u_px, 0)}, ${fmt(d.v_px, 0)})`
      : "target lost: searching";
    this.$("tracker-info").dataset.valid = String(!!d.valid);
    if (!this.calibration) this.refresh();
  }

  async refresh(vehicle = null) {
    if (this._asking) return;
    this._asking = true;
    try {
      const c = await rpc("tracker", "calibration", null, { vehicle, quiet: true, label: "tracker calibration" });
      this.calibration = c;
      const el = this.$("tracker-calibration");
      el.textContent = `calibration: ${c.points} points, reprojection ${fmt(c.rms_error_m * 100, 2)} cm RMS ` +
        `(${fmt(c.rms_error_px, 2)} px) · ` +
        c.pairs.map((p, i) => `${i + 1}: (${fmt(p.u_px, 0)}, ${fmt(p.v_px, 0)}) → (${fmt(p.x_m)}, ${fmt(p.y_m)}) m`).join(" · ");
      el.dataset.points = String(c.points);
      el.dataset.rmsErrorM = String(c.rms_error_m);
    } catch {
      // shown by rpc(); asked again with the next position
    } finally {
      this._asking = false;
    }
  }

  reset() { this.calibration = null; this.root.hidden = true; }
}
