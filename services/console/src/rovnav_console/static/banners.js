// Loud staleness: a full-width banner per missing thing (freshness.js words them), the gauges,
// the HUD and the map's arrow greyed with the age of the state they show.

import { ageS, assess, STATE_STALE_S } from "./freshness.js";

export class Banners {
  // view() -> {wsOpen, router, alive: Set, latest, rxAt}; map: NavMap; greyed: elements to grey
  constructor(header, view, map, greyed) {
    this.view = view; this.map = map; this.greyed = greyed;
    this.el = document.createElement("div");
    this.el.id = "banners";
    this.el.setAttribute("role", "alert");
    header.after(this.el);
    this.ages = greyed.map((g) => {
      const tag = document.createElement("div");
      tag.className = "stale-age";
      tag.hidden = true;
      g.append(tag);
      return tag;
    });
    this.current = "";
  }

  render(nowMs = performance.now()) {
    const v = this.view();
    const list = assess(v, nowMs);
    const key = list.map((b) => `${b.id}|${b.kind}|${b.text}`).join("\n");
    if (key !== this.current) {
      this.current = key;
      this.el.replaceChildren(...list.map((b) => {
        const div = document.createElement("div");
        div.className = `banner ${b.kind}`;
        div.dataset.banner = b.id;
        div.textContent = b.text;
        return div;
      }));
    }
    const age = ageS(v.rxAt, "estimator/state", nowMs, v.sinceMs);
    const stale = !v.wsOpen || v.router?.connected === false || age > STATE_STALE_S;
    const words = v.rxAt["estimator/state"] === undefined ? `no state for ${age.toFixed(1)} s` : `state ${age.toFixed(1)} s old`;
    this.greyed.forEach((g, i) => {
      g.classList.toggle("stale", stale);
      this.ages[i].hidden = !stale;
      this.ages[i].textContent = words;
    });
    const mapText = stale ? words : "";
    if (this.map.staleText !== mapText) { this.map.staleText = mapText; this.map.dirty = true; }
    document.body.classList.toggle("replay", list.some((b) => b.id === "replay"));
    return list;
  }
}
