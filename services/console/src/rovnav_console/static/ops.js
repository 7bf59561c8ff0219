// The operator's safety and situation views, started by app.js on its page state: STOP,
// staleness banners, command vs reality, the HUD, the layouts and the strip charts.

import { Banners } from "./banners.js";
import { ChartGroup } from "./charts.js";
import { Hud } from "./hud.js";
import { Layout } from "./layout.js";
import { StopControl } from "./stop.js";
import { ThrustPanel } from "./thrust.js";

const $ = (id) => document.getElementById(id);

// state: app.js's page state (latest, rxAt, alive, router, ws, vehicle); map: its NavMap
export function startOps(state, map) {
  const latest = (topic) => state.latest[topic];
  const header = document.querySelector("header");
  const stop = new StopControl(latest, (topic) => state.rxAt[topic], () => state.vehicle);
  const videoPanel = $("video").closest(".panel");
  const hud = new Hud($("video"));
  const layout = new Layout(header, videoPanel);
  const thrust = new ThrustPanel($("health").closest(".panel"), latest, () => state.rxAt);
  // when this page's view began: the WebSocket (re)opened or another vehicle was chosen (app.js
  // then replaces state.rxAt)
  const view = { ws: null, rxAt: null, sinceMs: performance.now() };
  const banners = new Banners(header, () => {
    const open = !!state.ws && state.ws.readyState === WebSocket.OPEN;
    if ((open && state.ws !== view.ws) || state.rxAt !== view.rxAt) {
      Object.assign(view, { ws: state.ws, rxAt: state.rxAt, sinceMs: performance.now() });
    }
    return { wsOpen: open, router: state.router, alive: new Set(state.alive[state.vehicle] || []),
      latest: state.latest, rxAt: state.rxAt, sinceMs: view.sinceMs };
  }, map, [document.querySelector(".panel.gauges"), hud.el]);
  const charts = new ChartGroup($("charts"));
  setInterval(() => {
    banners.render();
    thrust.render();
    hud.draw(latest("estimator/state") || {}, latest("pilot/status") || {});
  }, 100);
  // for tests and the curious: the live objects
  window.rovnavOps = { stop, hud, layout, thrust, banners, charts };
  return {
    onSample: (topic, d) => charts.onSample(topic, d),
    clear: () => charts.clear(),
  };
}
