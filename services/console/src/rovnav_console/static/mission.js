// Mission editing: waypoints by clicking the map (with a depth prompt), the waypoint table,
// pattern previews from the pilot's `pattern` RPC (upload false), sending, and mission files.
// Dragging, inserting, cell editing and undo/redo are in editor.js.

import { notice, number, postJson, rpc } from "./api.js";
import { DraftHistory, MapEditing, checkWaypoint, editableCell } from "./editor.js";

const $ = (id) => document.getElementById(id);
const MAX_DEPTH_M = 58.5, MAX_RADIUS_M = 50;

export class MissionEditor {
  constructor(map, vehicle) {
    this.map = map;
    this.vehicle = vehicle; // () => selected vehicle id
    this.draft = [];
    this.preview = null; // waypoints of the last pattern preview
    this._pending = null;
    this.history = new DraftHistory();
    this.previewing = false; // the map shows a pattern preview, not the draft
    this._wire();
    new MapEditing(map, this);
    this.render();
  }

  // Every change of the draft comes here: one undo step.
  changed(label = "") {
    this.history.record(this.draft);
    this.render();
    if (label) $("btn-undo").title = `undo: ${label}`;
  }
  undo() { this.draft = this.history.undo(); this.render(); }
  redo() { this.draft = this.history.redo(); this.render(); }

  _wire() {
    $("depth-form").addEventListener("submit", (e) => { e.preventDefault(); this._acceptPrompt(); });
    $("depth-cancel").addEventListener("click", () => this._closePrompt());
    $("depth-prompt").addEventListener("keydown", (e) => { if (e.key === "Escape") this._closePrompt(); });
    $("btn-send").addEventListener("click", () => this.send());
    $("btn-undo").addEventListener("click", () => this.undo());
    $("btn-redo").addEventListener("click", () => this.redo());
    document.addEventListener("keydown", (e) => {
      const t = e.target;
      if (!(e.ctrlKey || e.metaKey) || t.isContentEditable || ["INPUT", "SELECT", "TEXTAREA"].includes(t.tagName)) return;
      const k = e.key.toLowerCase();
      if (k === "z" && !e.shiftKey) { e.preventDefault(); this.undo(); }
      else if (k === "y" || (k === "z" && e.shiftKey)) { e.preventDefault(); this.redo(); }
    });
    $("btn-clear").addEventListener("click", () => { this.draft = []; this.preview = null; this.changed("clear"); });
    $("btn-load-current").addEventListener("click", () => this.loadCurrent());
    $("btn-save-json").addEventListener("click", () => this.save("json"));
    $("btn-save-toml").addEventListener("click", () => this.save("toml"));
    $("mission-file").addEventListener("change", (e) => this.loadFile(e.target));
    $("pattern-form").addEventListener("submit", (e) => { e.preventDefault(); this.previewPattern(); });
    $("btn-pattern-use").addEventListener("click", () => this.usePreview());
    $("pat-type").addEventListener("change", () => this._patternFields());
    this._patternFields();
  }

  // --- clicking on the map ---------------------------------------------------------------
  prompt(x, y) {
    this._pending = { x, y };
    $("depth-where").textContent = `waypoint ${this.draft.length} at x ${x.toFixed(1)} m N, y ${y.toFixed(1)} m E`;
    $("depth-prompt").hidden = false;
    $("wp-depth").focus();
    $("wp-depth").select();
  }
  _closePrompt() { $("depth-prompt").hidden = true; this._pending = null; }
  _acceptPrompt() {
    let z, r;
    try {
      z = number($("wp-depth"), "depth");
      r = number($("wp-radius"), "radius");
      if (z === undefined || z < 0 || z > MAX_DEPTH_M) throw new Error(`depth must be 0 to ${MAX_DEPTH_M} m`);
      if (r === undefined || !(r > 0) || r > MAX_RADIUS_M) throw new Error(`radius must be > 0 and at most ${MAX_RADIUS_M} m`);
    } catch (err) { notice(err.message, "error"); return; }
    this.draft.push({ x_m: this._pending.x, y_m: this._pending.y, z_m: z, radius_m: r });
    this._closePrompt();
    this.changed(`waypoint ${this.draft.length - 1} added`);
  }

  render() {
    this.previewing = false;
    this.map.handles = true;
    this.map.draft = this.draft;
    this.map.dirty = true;
    $("btn-undo").disabled = !this.history.canUndo;
    $("btn-redo").disabled = !this.history.canRedo;
    const body = $("waypoints").querySelector("tbody");
    body.replaceChildren();
    this.draft.forEach((wp, i) => {
      const tr = document.createElement("tr");
      const num = document.createElement("td"); num.textContent = String(i); tr.append(num);
      for (const f of ["x_m", "y_m", "z_m", "radius_m"]) {
        const td = document.createElement("td");
        td.textContent = wp[f].toFixed(1);
        editableCell(td, this, i, f);
        tr.append(td);
      }
      const td = document.createElement("td");
      if (i + 1 < this.draft.length) {
        const ins = document.createElement("button");
        ins.type = "button"; ins.textContent = "+"; ins.title = `insert a waypoint between ${i} and ${i + 1}`;
        ins.className = "insert";
        ins.addEventListener("click", () => {
          const a = this.draft[i], b = this.draft[i + 1];
          this.draft.splice(i + 1, 0, { x_m: (a.x_m + b.x_m) / 2, y_m: (a.y_m + b.y_m) / 2,
            z_m: (a.z_m + b.z_m) / 2, radius_m: Math.min(a.radius_m, b.radius_m) });
          this.changed(`waypoint ${i + 1} inserted`);
        });
        td.append(ins);
      }
      const del = document.createElement("button");
      del.type = "button"; del.textContent = "×"; del.title = "delete waypoint"; del.className = "delete";
      del.addEventListener("click", () => { this.draft.splice(i, 1); this.changed(`waypoint ${i} deleted`); });
      td.append(del); tr.append(td); body.append(tr);
    });
  }

  mission() { return { name: $("mission-name").value.trim() || "mission", waypoints: this.draft }; }

  async send() {
    if (!this.draft.length) { notice("the mission has no waypoints: click the map to add some", "error"); return; }
    try { this.draft.forEach((wp, i) => checkWaypoint(i, wp)); } catch (err) { notice(err.message, "error"); return; }
    try {
      const reply = await rpc("pilot", "mission", this.mission(), { vehicle: this.vehicle(), quiet: true });
      notice(`mission "${reply.name}" sent: ${reply.waypoints_total} waypoints`, "ok");
      this.loadCurrent(true);
    } catch { /* shown by rpc() */ }
  }

  async loadCurrent(quiet = false) {
    if (this._loading) return;
    this._loading = true;
    try {
      const reply = await rpc("pilot", "mission", null, { vehicle: this.vehicle(), quiet: true });
      this.map.mission = Array.isArray(reply.waypoints) ? reply.waypoints : [];
      this.map.dirty = true;
      if (!quiet) {
        this.draft = this.map.mission.map((w) => ({ ...w }));
        if (reply.name) $("mission-name").value = reply.name;
        this.changed("load current");
        notice(`loaded the pilot's mission "${reply.name}" (${this.draft.length} waypoints)`, "ok");
      }
    } catch { /* shown */ } finally { this._loading = false; }
  }

  // --- patterns --------------------------------------------------------------------------
  _patternFields() {
    const type = $("pat-type").value;
    for (const label of $("pattern-form").querySelectorAll("label[data-for]")) {
      label.hidden = !label.dataset.for.split(" ").includes(type);
    }
  }
  _patternRequest() {
    const type = $("pat-type").value;
    const req = {
      type, upload: false,
      start: { x_m: number($("pat-x"), "start x"), y_m: number($("pat-y"), "start y") },
      z_m: number($("pat-z"), "depth"), radius_m: number($("pat-r"), "radius"),
      heading_deg: number($("pat-heading"), "heading"),
    };
    for (const label of $("pattern-form").querySelectorAll("label[data-for]")) {
      if (label.hidden) continue;
      const input = label.querySelector("input"), key = input.id.slice(4);
      req[key] = number(input, key);
    }
    for (const [k, v] of Object.entries({ ...req, ...req.start })) {
      if (v === undefined) throw new Error(`pattern: ${k} is empty`);
    }
    return req;
  }
  async previewPattern() {
    let req;
    try { req = this._patternRequest(); } catch (err) { notice(err.message, "error"); return; }
    try {
      const reply = await rpc("pilot", "pattern", req, { vehicle: this.vehicle(), quiet: true });
      this.preview = reply.waypoints || [];
      this.map.draft = this.preview;
      this.previewing = true;
      this.map.handles = false;
      this.map.dirty = true;
      this.map.fit();
      this.previewName = reply.name;
      notice(`preview "${reply.name}": ${this.preview.length} waypoints (not sent; "Use as draft" then "Send mission")`, "ok");
    } catch { /* shown */ }
  }
  usePreview() {
    if (!this.preview) { notice("preview a pattern first", "error"); return; }
    this.draft = this.preview.map((w) => ({ x_m: w.x_m, y_m: w.y_m, z_m: w.z_m, radius_m: w.radius_m }));
    if (this.previewName) $("mission-name").value = this.previewName;
    this.preview = null;
    this.changed("use pattern");
  }

  // --- files -----------------------------------------------------------------------------
  async save(format) {
    if (!this.draft.length) { notice("nothing to save: the draft has no waypoints", "error"); return; }
    const { status, resp } = await postJson("/api/mission/format", { mission: this.mission(), format });
    if (status !== 200) { notice(`save: ${(await resp.json()).error}`, "error"); return; }
    const blob = new Blob([await resp.text()], { type: resp.headers.get("content-type") || "text/plain" });
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = `${this.mission().name.replace(/[^\w.-]+/g, "_")}.${format}`;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }
  async loadFile(input) {
    const file = input.files && input.files[0];
    if (!file) return;
    const text = await file.text();
    input.value = "";
    // geodetic files (.plan, WPL) are placed with the vehicle origin when the estimator has one
    const origin = this.origin ? this.origin() : null;
    const { resp } = await postJson("/api/mission/parse", { text, filename: file.name, origin });
    const reply = await resp.json();
    if (!reply.ok) { notice(`${file.name}: ${reply.error}`, "error"); return; }
    this.draft = reply.mission.waypoints;
    $("mission-name").value = reply.mission.name;
    this.changed(`load ${file.name}`);
    this.map.fit();
    notice(`loaded ${file.name}: ${this.draft.length} waypoints (not sent yet)`, "ok");
  }
}
