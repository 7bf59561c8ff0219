// One pilot in control: who holds control of the vehicle (this or another console), take and
// release, and a banner that announces every handover to everyone watching.

import { notice, postJson } from "./api.js";

const $ = (id) => document.getElementById(id);

export class ControlPanel {
  constructor() {
    this.session = null; // this browser's operator session id (null: watching only)
    this.console = null; // this console's instance id
    this.holder = null; // {console, session, name, since_t} or null
    this.bannerTimer = null;
    $("btn-take").addEventListener("click", () => this.change(true));
    $("btn-release").addEventListener("click", () => this.change(false));
  }

  mine(holder = this.holder) {
    return !!(holder && this.session && holder.session === this.session && holder.console === this.console);
  }

  setSession(session) { this.session = session || null; this.render(); }

  // {type: "control", holder, previous, reason, console?}: from the WebSocket or a reply
  onEvent(msg) {
    if (msg.console) this.console = msg.console;
    const before = this.holder;
    this.holder = msg.holder || null;
    if (msg.reason && msg.reason !== "hello") this.announce(before, this.holder, msg.reason);
    this.render();
  }

  who(holder) {
    if (!holder) return "nobody";
    return this.mine(holder) ? "you" : holder.name;
  }

  announce(before, after, reason) {
    let text, kind = "ok";
    if (reason === "gone") text = `control freed: the console of ${this.who(before)} has gone`;
    else if (!after) text = `control released by ${this.who(before)}`;
    else if (this.mine(after)) text = before ? `you took control from ${before.name}` : "you are in control";
    else if (this.mine(before)) { text = `control taken from you by ${after.name}`; kind = "error"; }
    else text = before ? `control passed from ${before.name} to ${after.name}` : `${after.name} took control`;
    const el = $("control-banner");
    el.textContent = text;
    el.className = `banner ${kind}`;
    el.hidden = false;
    clearTimeout(this.bannerTimer);
    this.bannerTimer = setTimeout(() => { el.hidden = true; }, 15000);
    notice(text, kind);
  }

  render() {
    const pill = $("control");
    pill.textContent = `control: ${this.who(this.holder)}`;
    pill.title = this.holder ? `${this.holder.name} since ${new Date(this.holder.since_t * 1000).toLocaleTimeString()}` : "";
    pill.className = `pill ${this.mine() ? "ok" : this.holder ? "warn" : ""}`;
    pill.dataset.holder = this.mine() ? "you" : this.holder ? "other" : "nobody";
    $("btn-take").hidden = !this.session || this.mine();
    $("btn-release").hidden = !this.mine();
    document.body.classList.toggle("in-control", this.mine());
  }

  async change(take) {
    const { status, resp } = await postJson("/api/control", { take });
    const reply = await resp.json().catch(() => ({ ok: false, error: `HTTP ${status}` }));
    if (!reply.ok) { notice(`control: ${reply.error}`, "error"); return; }
    // the WebSocket brings the change (and its announcement); the reply only fills gaps
    if (!this.holder !== !reply.holder) this.onEvent({ ...reply, reason: "" });
  }
}
