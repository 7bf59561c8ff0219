// What is missing, worded for the operator: the pure part of the staleness banners. Inputs are
// the page's latest samples and their receipt times (performance.now() ms); nothing here
// touches the page.

export const STATE_STALE_S = 1.0; // estimator/state runs at 50 Hz; a second without one is loud
export const ICB_STATUS_STALE_S = 2.0; // gateway/icb at 10 Hz
export const ICB_COMMAND_AGE_MAX_S = 0.5; // the ICB acting on a command older than this is wrong

// A topic never received is as old as the page's view of it (sinceMs: when the WebSocket opened
// or the vehicle was chosen), so a page that just opened does not flash a banner.
export const ageS = (rxAt, topic, nowMs, sinceMs = -Infinity) =>
  (nowMs - (rxAt[topic] === undefined ? sinceMs : rxAt[topic])) / 1000;
const ageWords = (s) => `${s.toFixed(1)} s`;

// view: {wsOpen, router: {connected}|undefined, alive: Set of services, latest, rxAt, sinceMs}
// Returns a list of {id, kind: "bad"|"warn"|"replay", text}, the most basic first.
export function assess(view, nowMs) {
  const out = [];
  const { latest, rxAt, alive } = view;
  if (!view.wsOpen) {
    out.push({ id: "console", kind: "bad", text: "CONSOLE UNREACHABLE: this page has no link to the console server; nothing shown is current" });
    return out;
  }
  if (view.router && view.router.connected === false) {
    out.push({ id: "router", kind: "bad", text: "ZENOH ROUTER LOST: the console cannot reach the router, so no sample or command gets through (every service looks absent because of this)" });
    return out;
  }
  if (alive.has("replay")) {
    out.push({ id: "replay", kind: "replay", text: "REPLAY: these samples come from a recording (rovnav replay), not from the vehicle" });
  }
  const stateAge = ageS(rxAt, "estimator/state", nowMs, view.sinceMs);
  if (stateAge > STATE_STALE_S) {
    const why = alive.has("estimator") ? "the estimator is alive but silent (stopped or no nav module data?)" : "the estimator service is absent";
    out.push({ id: "state", kind: "bad", text: `STATE STALE: no estimator/state for ${ageWords(stateAge)}; ${why}. Position, depth, attitude and heading are old.` });
  } else if (latest["pilot/status"]?.state_stale) {
    out.push({ id: "state", kind: "bad", text: "STATE STALE AT THE PILOT: the pilot gets no fresh state and holds the thrusters neutral" });
  }
  const icb = latest["gateway/icb"];
  const icbAge = ageS(rxAt, "gateway/icb", nowMs, view.sinceMs);
  if (icbAge > ICB_STATUS_STALE_S) {
    const why = alive.has("gateway") ? "the gateway is alive but publishes no ICB status" : "the gateway service is absent";
    out.push({ id: "icb", kind: "bad", text: `ICB LINK UNKNOWN: no gateway/icb for ${ageWords(icbAge)}; ${why}. Thruster commands may not reach the vehicle.` });
  } else if (icb && !icb.link_ok) {
    out.push({ id: "icb", kind: "bad", text: `ICB LINK LOST: no valid ICB reply on the RS-232 tether link (timeouts ${icb.timeouts ?? "--"}, bad replies ${icb.bad_replies ?? "--"}); the thrusters get no commands` });
  } else if (icb && Number.isFinite(icb.command_age_s) && icb.command_age_s > ICB_COMMAND_AGE_MAX_S) {
    out.push({ id: "icb", kind: "bad", text: `ICB BEHIND: the vehicle acts on a command ${icb.command_age_s.toFixed(2)} s old (more than ${ICB_COMMAND_AGE_MAX_S} s); what it does is not what is commanded now` });
  }
  return out;
}
