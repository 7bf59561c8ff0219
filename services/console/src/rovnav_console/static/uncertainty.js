// What the position uncertainty means for the mission: the 1-sigma circle is coloured against
// the mission's track spacing (a lawnmower's spacing: with sigma beyond half of it neighbouring
// tracks may overlap or leave gaps), and "fix position here" on the map sends a position fix
// with its sigma through the estimator's `position` RPC.

import { notice, number, rpc } from "./api.js";

const $ = (id) => document.getElementById(id);

// The mission's track spacing: its shortest leg (a lawnmower's cross legs, an expanding
// square's first legs, a square's side). NaN for fewer than two distinct waypoints.
export function trackSpacing(waypoints) {
  let best = NaN;
  for (let i = 1; i < (waypoints || []).length; i += 1) {
    const d = Math.hypot(waypoints[i].x_m - waypoints[i - 1].x_m, waypoints[i].y_m - waypoints[i - 1].y_m);
    if (d > 0.05 && !(d >= best)) best = d;
  }
  return best;
}

export const SIGMA_COLOURS = { good: "#06701f", fair: "#b07800", poor: "#b00000", none: "#c05000" };

// good: sigma within a quarter of the spacing; fair: within half; poor: beyond (tracks may be
// missed); none: no mission to compare with.
export function sigmaLevel(sigma, spacing) {
  if (!Number.isFinite(spacing) || !(spacing > 0) || !Number.isFinite(sigma)) return "none";
  if (sigma <= spacing / 4) return "good";
  if (sigma <= spacing / 2) return "fair";
  return "poor";
}

export class PositionFix {
  constructor(map, vehicle) {
    this.map = map;
    this.vehicle = vehicle;
    this.armed = false;
    this.at = null;
    map.canvas.addEventListener("contextmenu", (e) => {
      e.preventDefault();
      const p = map._eventPx(e), w = map.toWorld(p.u, p.v);
      this.open(Math.round(w.x * 10) / 10, Math.round(w.y * 10) / 10);
    });
    $("btn-fix-arm").addEventListener("click", () => {
      this.armed = !this.armed;
      $("btn-fix-arm").classList.toggle("active", this.armed);
      if (this.armed) notice("click the map where the vehicle is", "ok");
    });
    $("fix-form").addEventListener("submit", (e) => { e.preventDefault(); this.send(); });
    $("fix-cancel").addEventListener("click", () => this.close());
  }

  // the map's click goes here first: true if it was a fix (so no waypoint is added)
  takeClick(x, y) {
    if (!this.armed) return false;
    this.armed = false;
    $("btn-fix-arm").classList.remove("active");
    this.open(x, y);
    return true;
  }

  open(x, y) {
    this.at = { x, y };
    $("fix-where").textContent = `fix the position at x ${x.toFixed(1)} m N, y ${y.toFixed(1)} m E`;
    $("fix-prompt").hidden = false;
    $("fix-sigma").focus();
    $("fix-sigma").select();
  }

  close() { $("fix-prompt").hidden = true; this.at = null; }

  async send() {
    let sigma;
    try {
      sigma = number($("fix-sigma"), "sigma");
      if (sigma === undefined || sigma < 0 || sigma > 1000) throw new Error("sigma must be 0 to 1000 m");
    } catch (err) { notice(err.message, "error"); return; }
    const { x, y } = this.at;
    try {
      await rpc("estimator", "position", { x_m: x, y_m: y, sigma_m: sigma },
        { vehicle: this.vehicle(), quiet: true });
      notice(`position fixed at x ${x.toFixed(1)}, y ${y.toFixed(1)} m (sigma ${sigma} m)`, "ok");
      this.close();
    } catch { /* shown by rpc() */ }
  }
}
