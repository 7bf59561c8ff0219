// Editing the mission draft: drag waypoints on the map, insert one between two (the + handle at
// a leg's middle), edit the table's cells with the pilot's own rules, undo and redo.

import { notice } from "./api.js";

// The pilot's limits and messages (services/pilot mission.py), so a cell is refused here exactly
// as the pilot would refuse it.
export const MAX_DEPTH_M = 58.5, MAX_RADIUS_M = 50;
export const FIELDS = ["x_m", "y_m", "z_m", "radius_m"];
const HIT_PX = 9; // how near a waypoint or handle a press must be to grab it

export function checkWaypoint(index, wp) {
  for (const name of FIELDS) {
    const v = wp[name];
    if (typeof v !== "number") throw new Error(`waypoint ${index}: ${name} must be a number, got ${v}`);
    if (!Number.isFinite(v)) throw new Error(`waypoint ${index}: ${name} must be finite, got ${v}`);
  }
  if (!(wp.radius_m > 0 && wp.radius_m <= MAX_RADIUS_M)) {
    throw new Error(`waypoint ${index}: radius_m must be > 0 and <= ${MAX_RADIUS_M} m, got ${wp.radius_m}`);
  }
  if (!(wp.z_m >= 0 && wp.z_m <= MAX_DEPTH_M)) {
    throw new Error(`waypoint ${index}: z_m must be between 0 and ${MAX_DEPTH_M} m (pressure sensor range), got ${wp.z_m}`);
  }
}

// Parse a table cell: one finite number (Python float() syntax aside, what a person types).
export function parseCell(text) {
  const t = String(text).trim();
  if (!/^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(t)) return NaN;
  return Number(t);
}

const copy = (draft) => draft.map((w) => ({ ...w }));

// Snapshots of the draft: record() after every change, undo()/redo() give the one to show.
export class DraftHistory {
  constructor(limit = 200) { this.limit = limit; this.stack = [[]]; this.at = 0; }
  record(draft) {
    this.stack = this.stack.slice(0, this.at + 1);
    this.stack.push(copy(draft));
    if (this.stack.length > this.limit) this.stack.shift();
    this.at = this.stack.length - 1;
  }
  get canUndo() { return this.at > 0; }
  get canRedo() { return this.at < this.stack.length - 1; }
  undo() { if (this.canUndo) this.at -= 1; return copy(this.stack[this.at]); }
  redo() { if (this.canRedo) this.at += 1; return copy(this.stack[this.at]); }
}

// Midpoint of leg i -> i+1, where a press inserts a waypoint (depth and radius of the two ends).
export function midpoint(a, b) {
  return { x_m: (a.x_m + b.x_m) / 2, y_m: (a.y_m + b.y_m) / 2, z_m: (a.z_m + b.z_m) / 2,
    radius_m: Math.min(a.radius_m, b.radius_m) };
}

const round1 = (v) => Math.round(v * 10) / 10;

// Pointer handling on the map canvas ahead of the map's own pan and click: a press on a draft
// waypoint drags it, on a leg's + handle inserts a waypoint there and drags it; anything else is
// left to the map. `editor` is the MissionEditor (draft, changed(), render()).
export class MapEditing {
  constructor(map, editor) {
    this.map = map;
    this.editor = editor;
    this.drag = null; // {index, moved}
    map.handles = true; // the map draws the + handles between draft waypoints
    const c = map.canvas;
    // capture listeners on the target run before the map's, so a grab never pans
    c.addEventListener("pointerdown", (e) => this.down(e), { capture: true });
    c.addEventListener("pointermove", (e) => this.move(e), { capture: true });
    c.addEventListener("pointerup", (e) => this.up(e), { capture: true });
  }

  hit(e) {
    if (this.editor.previewing) return null; // a pattern preview is not the draft
    const p = this.map._eventPx(e);
    const near = (wp) => { const s = this.map.toScreen({ x: wp.x_m, y: wp.y_m }); return Math.hypot(s.u - p.u, s.v - p.v); };
    const d = this.editor.draft;
    let best = null;
    d.forEach((wp, i) => { const r = near(wp); if (r <= HIT_PX && (!best || r < best.r)) best = { kind: "point", index: i, r }; });
    if (best) return best;
    for (let i = 0; i + 1 < d.length; i += 1) {
      const r = near(midpoint(d[i], d[i + 1]));
      if (r <= HIT_PX) return { kind: "insert", index: i + 1, r };
    }
    return null;
  }

  down(e) {
    if (e.button !== 0) return;
    const h = this.hit(e);
    if (!h) return;
    e.stopImmediatePropagation();
    e.preventDefault();
    const d = this.editor.draft;
    if (h.kind === "insert") {
      d.splice(h.index, 0, midpoint(d[h.index - 1], d[h.index]));
      this.editor.render();
    }
    // one undo step per grab, recorded when it is let go
    this.drag = { index: h.index, moved: false, inserted: h.kind === "insert" };
    this.map.canvas.setPointerCapture?.(e.pointerId);
  }

  move(e) {
    if (!this.drag) {
      this.map.canvas.style.cursor = this.hit(e) ? "grab" : "";
      return;
    }
    e.stopImmediatePropagation();
    const p = this.map._eventPx(e), w = this.map.toWorld(p.u, p.v);
    const wp = this.editor.draft[this.drag.index];
    wp.x_m = round1(w.x); wp.y_m = round1(w.y);
    this.drag.moved = true;
    this.editor.render();
  }

  up(e) {
    if (!this.drag) return;
    e.stopImmediatePropagation();
    const { index, moved, inserted } = this.drag;
    this.drag = null;
    if (inserted) this.editor.changed(`waypoint ${index} inserted`);
    else if (moved) this.editor.changed(`waypoint ${index} moved`);
  }
}

// Table cells: x, y, z and r are editable in place; Enter or leaving the cell applies the value if
// the pilot would take it, otherwise the cell is marked and the draft keeps its value.
export function editableCell(td, editor, index, field) {
  td.contentEditable = "true";
  td.dataset.field = field;
  td.spellcheck = false;
  const apply = () => {
    const wp = editor.draft[index];
    if (!wp) return;
    const value = parseCell(td.textContent);
    const candidate = { ...wp, [field]: value };
    try {
      if (Number.isNaN(value)) throw new Error(`waypoint ${index}: ${field} must be a number, got "${td.textContent.trim()}"`);
      checkWaypoint(index, candidate);
    } catch (err) {
      td.classList.add("invalid");
      td.title = err.message;
      notice(err.message, "error");
      return;
    }
    td.classList.remove("invalid");
    td.title = "";
    if (wp[field] !== value) {
      wp[field] = value;
      editor.changed(`waypoint ${index} ${field} = ${value}`);
    }
  };
  td.addEventListener("keydown", (e) => {
    if (e.key === "Enter") { e.preventDefault(); td.blur(); }
    if (e.key === "Escape") { td.textContent = editor.draft[index][field].toFixed(1); td.blur(); }
    e.stopPropagation(); // typing digits is not manual flight
  });
  td.addEventListener("blur", apply);
}
