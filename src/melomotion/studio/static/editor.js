// melomotion studio: the timeline editor. One canvas: the music lane (waveform, beats, downbeats,
// phrases, rests, the melody's notes), a time axis in seconds and bars, then one lane per joint
// (grouped by the robot's joint groups) with its limit band, the commanded trajectory (as the
// servos are sent it) and the cues as keyframes.
//
// Mouse: click empty space to seek; drag on the music lane to select a region (loop it, lock it);
// click a keyframe to select it (shift adds), drag to move in time and value (a cue moves as one:
// its joints share its time); shift-drag on a lane for a box; double-click a lane to add a
// keyframe. Keys: Delete removes, Ctrl+Z / Ctrl+Shift+Z (or Ctrl+Y) undo and redo, +/- zoom.
// Wheel scrolls; Ctrl+wheel zooms.

const MUSIC_H = 96, AXIS_H = 22, LANE_H = 54, GROUP_H = 16, LABEL_W = 118, HIT = 7;
const UNDO_LIMIT = 200;
const INBETWEEN_S = 0.05; // in-between cues of a sigmoid or KB segment, 20 a second
const COLORS = ["#e8a33d", "#5fb878", "#e05d5d", "#b48ce6", "#4cc3d9", "#f2d45c", "#ee8fc7", "#9bd"];

export class Editor {
  constructor(canvas, hooks) {
    this.cv = canvas;
    this.ctx = canvas.getContext("2d");
    this.hooks = hooks; // {now(), seek(t), changed(reason), status(msg, bad)}
    this.robot = null; // {joints: [{name, group, min, max, home, max_speed_dps}]}
    this.analysis = null;
    this.wave = null;
    this.perf = null; // the preview: joints, t, q, late
    this.cues = []; // the editable cue list (performance cue dicts)
    this.locks = [];
    this.selected = new Set(); // "cueIndex:joint" keys, rebuilt after each reorder
    this.region = null; // [t0, t1]
    this.loop = false;
    this.snap = "beats";
    this.t0 = 0;
    this.pxs = 0; // pixels per second (0: fit on the next layout)
    this.undoStack = [];
    this.redoStack = [];
    this.drag = null;
    this.dirty = true;
    this.stats = { draws: 0, drawMs: [], dragDraws: [] };
    this.lateCues = new Set();
    this.bind();
  }

  // ---- data -------------------------------------------------------------------------------
  setRobot(robot) { this.robot = robot; this.layout(); }
  setAnalysis(a, wave) { this.analysis = a; this.wave = wave; this.pxs = 0; this.layout(); }
  setPerformance(preview, { keepHistory = false } = {}) {
    this.perf = preview;
    if (!preview) { this.cues = []; this.locks = []; this.lateCues = new Set(); this.layout(); return; }
    this.cues = preview.cue_list.map((c) => ({ ...c, targets: { ...c.targets }, cause: { ...(c.cause || {}) } }));
    this.locks = (preview.locks || []).map((p) => [...p]);
    this.lateCues = new Set((preview.late || []).map((l) => l.cue));
    this.hasInterp = this.cues.some((c) => derived(c) || (c.cause && c.cause.interpolation));
    if (!keepHistory) { this.undoStack = []; this.redoStack = []; }
    this.selected.clear();
    this.layout();
  }
  duration() {
    return Math.max(this.analysis ? this.analysis.duration_s : 0, this.perf ? this.perf.duration_s : 0, 1);
  }
  joints() { return this.robot ? this.robot.joints : []; }

  // ---- geometry ---------------------------------------------------------------------------
  layout() {
    const groups = [];
    for (const j of this.joints()) {
      let g = groups.find((x) => x.name === (j.group || "joints"));
      if (!g) groups.push((g = { name: j.group || "joints", joints: [] }));
      g.joints.push(j);
    }
    let y = MUSIC_H + AXIS_H;
    this.lanes = [];
    for (const g of groups) {
      y += GROUP_H;
      for (const j of g.joints) { this.lanes.push({ joint: j, group: g.name, y, h: LANE_H }); y += LANE_H; }
    }
    this.groups = groups;
    const H = Math.max(y + 6, MUSIC_H + AXIS_H + 120);
    const W = Math.max(600, this.cv.parentElement ? this.cv.parentElement.clientWidth - 4 : 1400);
    if (this.cv.width !== W || this.cv.height !== H) { this.cv.width = W; this.cv.height = H; }
    if (!this.pxs) this.fit();
    this.clampView();
    this.dirty = true;
  }
  plotW() { return this.cv.width - LABEL_W; }
  fit() { this.t0 = 0; this.pxs = this.plotW() / this.duration(); }
  clampView() {
    const minPxs = this.plotW() / this.duration();
    this.pxs = Math.min(Math.max(this.pxs, minPxs), 4000);
    const span = this.plotW() / this.pxs;
    this.t0 = Math.min(Math.max(0, this.t0), Math.max(0, this.duration() - span));
  }
  zoom(factor, atT = null) {
    const at = atT ?? this.t0 + this.plotW() / this.pxs / 2;
    const xAt = (at - this.t0) * this.pxs;
    this.pxs *= factor;
    this.clampView();
    this.t0 = at - xAt / this.pxs;
    this.clampView();
    this.dirty = true;
  }
  x(t) { return LABEL_W + (t - this.t0) * this.pxs; }
  tAt(px) { return this.t0 + (px - LABEL_W) / this.pxs; }
  laneAt(py) { return this.lanes.find((l) => py >= l.y && py < l.y + l.h) || null; }
  vy(lane, v) { const j = lane.joint, pad = 6; return lane.y + pad + (1 - (v - j.min) / (j.max - j.min || 1)) * (lane.h - 2 * pad); }
  vAt(lane, py) { const j = lane.joint, pad = 6; return j.min + (1 - (py - lane.y - pad) / (lane.h - 2 * pad)) * (j.max - j.min); }

  keyframes(lane) {
    const out = [];
    const name = lane.joint.name;
    this.cues.forEach((c, i) => { if (name in c.targets && !derived(c)) out.push({ i, t: c.t, v: c.targets[name] }); });
    return out;
  }
  hit(px, py) {
    const lane = this.laneAt(py);
    if (!lane) return null;
    let best = null, bestD = HIT;
    const tLo = this.tAt(px - HIT), tHi = this.tAt(px + HIT);
    const name = lane.joint.name;
    for (let i = this.firstCueAt(tLo); i < this.cues.length && this.cues[i].t <= tHi; i++) {
      const c = this.cues[i];
      if (!(name in c.targets) || derived(c)) continue;
      const d = Math.hypot(this.x(c.t) - px, this.vy(lane, c.targets[name]) - py);
      if (d <= bestD) { best = { i, joint: name, lane }; bestD = d; }
    }
    return best;
  }
  firstCueAt(t) {
    let lo = 0, hi = this.cues.length;
    while (lo < hi) { const m = (lo + hi) >> 1; if (this.cues[m].t < t) lo = m + 1; else hi = m; }
    return lo;
  }
  snapTimes() {
    const a = this.analysis;
    if (!a || this.snap === "none") return null;
    return this.snap === "onsets" ? a.onsets : this.snap === "downbeats" ? a.downbeats : a.beats;
  }
  snapT(t) {
    const grid = this.snapTimes();
    if (!grid || !grid.length) return t;
    let lo = 0, hi = grid.length - 1;
    while (lo < hi) { const m = (lo + hi) >> 1; if (grid[m] < t) lo = m + 1; else hi = m; }
    const cand = [grid[lo], grid[Math.max(0, lo - 1)]];
    const near = cand.reduce((a, b) => (Math.abs(b - t) < Math.abs(a - t) ? b : a));
    return Math.abs(near - t) * this.pxs <= 12 ? near : t;
  }

  // ---- editing ----------------------------------------------------------------------------
  snapshot() { return JSON.stringify({ cues: this.cues, locks: this.locks }); }
  restore(s) {
    const d = JSON.parse(s);
    this.cues = d.cues; this.locks = d.locks; this.selected.clear(); this.dirty = true;
    this.hasInterp = this.cues.some((c) => derived(c) || (c.cause && c.cause.interpolation));
  }
  remember() {
    this.undoStack.push(this.snapshot());
    if (this.undoStack.length > UNDO_LIMIT) this.undoStack.shift();
    this.redoStack = [];
  }
  undo() {
    if (!this.undoStack.length) return false;
    this.redoStack.push(this.snapshot());
    this.restore(this.undoStack.pop());
    this.hooks.changed("undo");
    return true;
  }
  redo() {
    if (!this.redoStack.length) return false;
    this.undoStack.push(this.snapshot());
    this.restore(this.redoStack.pop());
    this.hooks.changed("redo");
    return true;
  }
  markEdited(c, action) {
    if (c.cause && c.cause.kind === "edited") { c.cause.action = action; return; }
    c.cause = { kind: "edited", action, was: c.cause || {} };
  }
  limitOf(name) { return this.joints().find((j) => j.name === name); }
  clampV(name, v) { const j = this.limitOf(name); return Math.min(j.max, Math.max(j.min, v)); }
  sortCues() {
    const keyed = this.cues.map((c, i) => ({ c, i }));
    keyed.sort((a, b) => a.c.t - b.c.t || a.i - b.i);
    const remap = new Map(keyed.map((k, n) => [k.i, n]));
    this.cues = keyed.map((k) => k.c);
    this.selected = new Set([...this.selected].map((k) => { const [i, j] = k.split(":"); return `${remap.get(+i)}:${j}`; }));
    return remap;
  }
  deleteSelected() {
    if (!this.selected.size) return;
    this.remember();
    for (const k of this.selected) { const [i, j] = k.split(":"); delete this.cues[+i].targets[j]; this.markEdited(this.cues[+i], "removed " + j); }
    this.cues = this.cues.filter((c) => Object.keys(c.targets).length);
    this.selected.clear();
    if (this.hasInterp) this.rebake();
    this.hooks.changed("delete");
  }
  addKey(lane, t, v) {
    this.remember();
    const name = lane.joint.name;
    v = this.clampV(name, v);
    t = Math.max(0, Math.min(this.duration(), this.snapT(t)));
    const near = this.cues.findIndex((c) => Math.abs(c.t - t) * this.pxs < 4 && !(name in c.targets));
    if (near >= 0) { this.cues[near].targets[name] = v; this.markEdited(this.cues[near], "added " + name); this.selected = new Set([`${near}:${name}`]); }
    else {
      this.cues.push({ t, targets: { [name]: v }, acceleration: null, speed: null, duration: null, cause: { kind: "edited", action: "added", was: {} } });
      this.selected = new Set([`${this.cues.length - 1}:${name}`]);
      this.sortCues();
    }
    if (this.hasInterp) this.rebake();
    this.hooks.changed("add");
  }
  setKey(name, t, v, windowS = 0.06) {
    // live-drive recording: the keyframe of joint `name` at time t (written into one already
    // within windowS of t, not a second beside it)
    v = this.clampV(name, v);
    let i = this.cues.findIndex((c) => Math.abs(c.t - t) <= windowS && name in c.targets);
    if (i < 0) i = this.cues.findIndex((c) => Math.abs(c.t - t) <= windowS);
    if (i >= 0) { this.cues[i].targets[name] = v; this.markEdited(this.cues[i], "recorded"); }
    else { this.cues.push({ t, targets: { [name]: v }, acceleration: null, speed: null, duration: null, cause: { kind: "edited", action: "recorded", was: {} } }); this.sortCues(); }
    this.dirty = true;
  }
  lockRegion() {
    if (!this.region) return false;
    this.remember();
    this.locks.push([Math.max(0, this.region[0]), this.region[1]]);
    this.hooks.changed("lock");
    return true;
  }
  clearLocks() { if (!this.locks.length) return; this.remember(); this.locks = []; this.hooks.changed("unlock"); }
  locked(t) { return this.locks.some(([a, b]) => t >= a && t <= b); }

  // ---- segment interpolation --------------------------------------------------------------
  // A keyframe's segment (from the joint's previous keyframe to it) is "step" (one cue: the
  // servo's own move, the default), "sigmoid" (the thesis's normalised logistic, eq. 5.9) or
  // "kb" (a Kochanek-Bartels spline through the neighbouring keyframes, tension, continuity and
  // bias 0). Sigmoid and KB segments are carried out by in-between cues every INBETWEEN_S,
  // marked {kind: "interpolated"} and recomputed from the keyframes after every edit; the
  // keyframe keeps its choice in cause.interpolation[joint].
  interpolationOf(i, name) { const m = this.cues[i].cause && this.cues[i].cause.interpolation; return (m && m[name]) || "step"; }
  setInterpolation(kind) {
    if (!this.selected.size) return false;
    this.remember();
    for (const k of this.selected) {
      const [i, name] = k.split(":");
      const c = this.cues[+i];
      this.markEdited(c, "interpolation");
      c.cause.interpolation = { ...(c.cause.interpolation || {}), [name]: kind };
      if (kind === "step") delete c.cause.interpolation[name];
    }
    this.rebake();
    this.hooks.changed("interpolation");
    return true;
  }
  rebake() {
    const sel = [...this.selected].map((k) => { const [i, j] = k.split(":"); return [this.cues[+i], j]; });
    const keys = this.cues.filter((c) => !derived(c));
    const add = new Map();
    for (const j of this.joints()) {
      const ks = keys.filter((c) => j.name in c.targets);
      for (let n = 1; n < ks.length; n++) {
        const kind = (ks[n].cause && ks[n].cause.interpolation && ks[n].cause.interpolation[j.name]) || "step";
        if (kind === "step") continue;
        const a = ks[n - 1], b = ks[n], span = b.t - a.t;
        if (span < 2 * INBETWEEN_S) continue;
        const p = ks.map((c) => c.targets[j.name]), t = ks.map((c) => c.t);
        const [m0, m1] = kbTangents(p, t, n - 1, n);
        for (let x = a.t + INBETWEEN_S; x < b.t - INBETWEEN_S / 2; x += INBETWEEN_S) {
          const u = (x - a.t) / span;
          const v = kind === "sigmoid" ? p[n - 1] + (p[n] - p[n - 1]) * normalizedLogistic(u) : hermite(p[n - 1], p[n], m0, m1, u);
          const at = Math.round(x * 1000) / 1000;
          if (!add.has(at)) add.set(at, { t: at, targets: {}, acceleration: null, speed: null, duration: null, cause: { kind: "interpolated", interpolation: {} } });
          const cue = add.get(at);
          cue.targets[j.name] = Math.round(Math.min(j.max, Math.max(j.min, v)) * 1000) / 1000;
          cue.cause.interpolation[j.name] = kind;
        }
      }
    }
    this.cues = [...keys, ...add.values()].sort((x, y) => x.t - y.t || derived(x) - derived(y));
    const at = new Map(this.cues.map((c, i) => [c, i]));
    this.selected = new Set(sel.filter(([c]) => at.has(c)).map(([c, j]) => `${at.get(c)}:${j}`));
    this.hasInterp = add.size > 0 || keys.some((c) => c.cause && c.cause.interpolation && Object.keys(c.cause.interpolation).length);
    this.dirty = true;
  }

  // required speed into and out of a cue's joint, from the neighbouring keyframes of that joint
  unreachable(i, name) {
    const j = this.limitOf(name);
    if (!j || !j.max_speed_dps) return false;
    const c = this.cues[i];
    let prevT = 0, prevV = j.home;
    for (let k = i - 1; k >= 0; k--) if (name in this.cues[k].targets) { prevT = this.cues[k].t; prevV = this.cues[k].targets[name]; break; }
    const dt = c.t - prevT, dv = Math.abs(c.targets[name] - prevV);
    return dv > 0.5 && (dt <= 0 || dv / dt > j.max_speed_dps * 1.001);
  }

  // ---- pointer ----------------------------------------------------------------------------
  bind() {
    const cv = this.cv;
    const pos = (e) => { const r = cv.getBoundingClientRect(); return [(e.clientX - r.left) * (cv.width / r.width), (e.clientY - r.top) * (cv.height / r.height)]; };
    cv.addEventListener("pointerdown", (e) => {
      const [px, py] = pos(e);
      if (px < LABEL_W) return;
      try { cv.setPointerCapture(e.pointerId); } catch (err) { /* a synthetic or ended pointer */ }
      const h = this.hit(px, py);
      if (h) {
        const key = `${h.i}:${h.joint}`;
        if (e.shiftKey) { this.selected.has(key) ? this.selected.delete(key) : this.selected.add(key); }
        else if (!this.selected.has(key)) this.selected = new Set([key]);
        this.drag = { kind: "key", grab: h, px, py, before: this.snapshot(), moved: false, t0: performance.now() };
      } else if (py < MUSIC_H + AXIS_H) {
        this.drag = { kind: "region", px, py, t: this.tAt(px), moved: false };
      } else if (e.shiftKey && this.laneAt(py)) {
        this.drag = { kind: "box", px, py, x1: px, y1: py, moved: false };
      } else {
        this.drag = { kind: "seek", px, py, moved: false };
      }
      this.dirty = true;
    });
    cv.addEventListener("pointermove", (e) => {
      const [px, py] = pos(e);
      const d = this.drag;
      if (!d) { cv.style.cursor = this.hit(px, py) ? "grab" : px > LABEL_W ? "crosshair" : "default"; return; }
      if (Math.abs(px - d.px) + Math.abs(py - d.py) > 3) d.moved = true;
      if (d.kind === "key" && d.moved) this.dragKeys(d, px, py, e.altKey);
      else if (d.kind === "region" && d.moved) { const t = this.tAt(px); this.region = [Math.min(d.t, t), Math.max(d.t, t)].map((v) => Math.max(0, Math.min(this.duration(), v))); }
      else if (d.kind === "box") { d.x1 = px; d.y1 = py; }
      this.dirty = true;
    });
    const up = (e) => {
      const d = this.drag;
      if (!d) return;
      const [px] = pos(e);
      this.drag = null;
      if (d.kind === "key" && d.moved) {
        this.undoStack.push(d.before);
        if (this.undoStack.length > UNDO_LIMIT) this.undoStack.shift();
        this.redoStack = [];
        this.hooks.changed("drag");
        this.stats.lastDrag = { draws: d.draws || 0, ms: performance.now() - d.t0 };
      } else if (d.kind === "box") {
        const ta = this.tAt(Math.min(d.px, d.x1)), tb = this.tAt(Math.max(d.px, d.x1));
        const ya = Math.min(d.py, d.y1), yb = Math.max(d.py, d.y1);
        if (!e.shiftKey) this.selected.clear();
        for (const lane of this.lanes) {
          if (lane.y + lane.h < ya || lane.y > yb) continue;
          for (const k of this.keyframes(lane)) {
            const ky = this.vy(lane, k.v);
            if (k.t >= ta && k.t <= tb && ky >= ya && ky <= yb) this.selected.add(`${k.i}:${lane.joint.name}`);
          }
        }
      } else if (!d.moved && d.kind !== "key") {
        if (d.kind === "seek") this.selected.clear();
        if (d.kind === "region" && this.region && !(d.t >= this.region[0] && d.t <= this.region[1])) this.region = null;
        this.hooks.seek(Math.max(0, Math.min(this.duration(), this.tAt(px))));
      }
      this.dirty = true;
    };
    cv.addEventListener("pointerup", up);
    cv.addEventListener("pointercancel", up);
    cv.addEventListener("dblclick", (e) => {
      const [px, py] = pos(e);
      const lane = this.laneAt(py);
      if (lane && px > LABEL_W && !this.hit(px, py)) this.addKey(lane, this.tAt(px), this.vAt(lane, py));
    });
    cv.addEventListener("wheel", (e) => {
      e.preventDefault();
      const [px] = pos(e);
      if (e.ctrlKey || e.metaKey) this.zoom(e.deltaY < 0 ? 1.25 : 0.8, this.tAt(px));
      else { this.t0 += ((e.deltaX || e.deltaY) / this.pxs); this.clampView(); }
      this.dirty = true;
    }, { passive: false });
  }

  dragKeys(d, px, py, free) {
    // move every selected keyframe: its cue in time (snapped), its joint in value (clamped);
    // positions are computed from where each cue was when the drag began (cue identity)
    if (!d.origMap) {
      d.origMap = new Map(this.cues.map((c) => [c, { t: c.t, targets: { ...c.targets } }]));
      d.sel = [...this.selected].map((k) => { const [i, j] = k.split(":"); return [this.cues[+i], j]; });
      d.grabCue = this.cues[d.grab.i];
    }
    const g = d.origMap.get(d.grabCue);
    const want = g.t + (px - d.px) / this.pxs;
    // a vertical drag keeps the time; a sideways one snaps (Alt: free)
    const dt = Math.abs(px - d.px) < 4 ? 0 : (free ? want : this.snapT(want)) - g.t;
    const lane = d.grab.lane;
    const dv = this.vAt(lane, py) - this.vAt(lane, d.py);
    const span = lane.joint.max - lane.joint.min || 1;
    for (const c of new Set(d.sel.map(([c]) => c))) c.t = Math.max(0, Math.min(this.duration(), d.origMap.get(c).t + dt));
    for (const [c, name] of d.sel) {
      const lim = this.limitOf(name);
      const v = d.origMap.get(c).targets[name] + (dv * (lim.max - lim.min)) / span;
      c.targets[name] = Math.round(this.clampV(name, v) * 1000) / 1000;
      this.markEdited(c, "moved");
    }
    const order = this.cues.map((c, i) => [c, i]);
    order.sort((x, y) => x[0].t - y[0].t || x[1] - y[1]);
    this.cues = order.map(([c]) => c);
    const at = new Map(this.cues.map((c, i) => [c, i]));
    this.selected = new Set(d.sel.map(([c, j]) => `${at.get(c)}:${j}`));
    d.grab = { ...d.grab, i: at.get(d.grabCue) };
    if (this.hasInterp) { this.rebake(); d.grab = { ...d.grab, i: this.cues.indexOf(d.grabCue) }; }
    d.draws = (d.draws || 0) + 1;
  }

  // ---- drawing ----------------------------------------------------------------------------
  draw() {
    const t0 = performance.now();
    const { ctx, cv } = this;
    const W = cv.width, H = cv.height;
    const d0 = this.drag;
    if (d0 && d0.kind === "key" && d0.moved && d0.sel && !this.locks.length && !this.region) {
      // a keyframe drag repaints only the lanes it changes (the browser composites less)
      const names = new Set(d0.sel.map(([, j]) => j));
      this.drawLanes(this.t0, this.t0 + this.plotW() / this.pxs, names);
      const t = this.hooks.now();
      ctx.strokeStyle = "#fff"; ctx.lineWidth = 1.5;
      for (const lane of this.lanes) {
        if (!names.has(lane.joint.name)) continue;
        ctx.beginPath(); ctx.moveTo(this.x(t), lane.y); ctx.lineTo(this.x(t), lane.y + lane.h); ctx.stroke();
      }
      this.finishDraw(t0);
      return;
    }
    ctx.fillStyle = "#15171c"; ctx.fillRect(0, 0, W, H);
    if (!this.analysis && !this.perf) { this.drawEmpty(); this.finishDraw(t0); return; }
    const tA = this.t0, tB = this.t0 + this.plotW() / this.pxs;
    this.drawMusic(tA, tB);
    this.drawAxis(tA, tB);
    this.drawLanes(tA, tB);
    if (!this.perf) {
      ctx.fillStyle = "#aab"; ctx.font = "14px sans-serif";
      ctx.fillText("Press Generate: the dance appears in these lanes, its cues as keyframes to drag.", LABEL_W + 20, MUSIC_H + AXIS_H + GROUP_H + 24);
    }
    // locks, region, playhead over everything
    ctx.save(); ctx.beginPath(); ctx.rect(LABEL_W, 0, W - LABEL_W, H); ctx.clip();
    for (const [a, b] of this.locks) {
      ctx.fillStyle = "rgba(160,160,170,.16)"; ctx.fillRect(this.x(a), MUSIC_H + AXIS_H, this.x(b) - this.x(a), H);
      ctx.strokeStyle = "rgba(200,200,210,.6)"; ctx.setLineDash([4, 3]); ctx.strokeRect(this.x(a), MUSIC_H + AXIS_H, this.x(b) - this.x(a), H - MUSIC_H - AXIS_H - 1); ctx.setLineDash([]);
      ctx.fillStyle = "#ccd"; ctx.font = "11px sans-serif"; ctx.fillText("locked", this.x(a) + 4, MUSIC_H + AXIS_H + 12);
    }
    if (this.region) {
      ctx.fillStyle = this.loop ? "rgba(90,180,120,.22)" : "rgba(90,140,220,.22)";
      ctx.fillRect(this.x(this.region[0]), 0, this.x(this.region[1]) - this.x(this.region[0]), H);
    }
    const d = this.drag;
    if (d && d.kind === "box") { ctx.strokeStyle = "#9cf"; ctx.strokeRect(Math.min(d.px, d.x1), Math.min(d.py, d.y1), Math.abs(d.x1 - d.px), Math.abs(d.y1 - d.py)); }
    const t = this.hooks.now();
    ctx.strokeStyle = "#fff"; ctx.lineWidth = 1.5; ctx.beginPath(); ctx.moveTo(this.x(t), 0); ctx.lineTo(this.x(t), H); ctx.stroke();
    ctx.restore();
    this.cv.dataset.playhead = t.toFixed(3);
    this.finishDraw(t0);
  }
  finishDraw(t0) {
    const ms = performance.now() - t0;
    this.stats.draws++;
    this.stats.drawMs.push(ms);
    if (this.stats.drawMs.length > 600) this.stats.drawMs.shift();
    if (this.drag && this.drag.kind === "key" && this.drag.moved) this.stats.dragDraws.push({ at: performance.now(), ms });
    this.dirty = false;
  }
  drawEmpty() {
    const { ctx } = this;
    ctx.fillStyle = "#aab"; ctx.font = "15px sans-serif";
    const lines = [
      "Nothing to edit yet.",
      "1. Choose a song above (the bundled ones are listed) or upload one.",
      "2. Press Generate: the dance appears here, one lane per joint, its cues as keyframes.",
      "3. Drag keyframes, double-click to add, Delete to remove; Ctrl+Z undoes. Edits save themselves.",
    ];
    lines.forEach((l, i) => ctx.fillText(l, 30, 40 + i * 26));
  }
  drawMusic(tA, tB) {
    const { ctx } = this, W = this.cv.width, a = this.analysis;
    ctx.fillStyle = "#1b1e25"; ctx.fillRect(0, 0, W, MUSIC_H);
    ctx.fillStyle = "#889"; ctx.font = "11px sans-serif";
    ctx.fillText("music", 8, 14); ctx.fillText("waveform, beats,", 8, 30); ctx.fillText("phrases, rests,", 8, 44); ctx.fillText("melody", 8, 58);
    if (!a) return;
    ctx.save(); ctx.beginPath(); ctx.rect(LABEL_W, 0, W - LABEL_W, MUSIC_H); ctx.clip();
    ctx.fillStyle = "rgba(120,160,220,.10)";
    a.phrases.forEach(([s, e], i) => { if (i % 2 === 0 && e >= tA && s <= tB) ctx.fillRect(this.x(s), 0, this.x(e) - this.x(s), MUSIC_H); });
    ctx.fillStyle = "rgba(220,80,80,.22)";
    a.rests.forEach(([s, e]) => { if (e >= tA && s <= tB) ctx.fillRect(this.x(s), 0, this.x(e) - this.x(s), MUSIC_H); });
    const w = this.wave, mid = MUSIC_H * 0.42, amp = MUSIC_H * 0.36;
    if (w && w.min.length) {
      ctx.fillStyle = "#4a6a8f";
      const per = w.duration_s / w.min.length;
      for (let px = LABEL_W; px < W; px++) {
        const ta = this.tAt(px), tb = this.tAt(px + 1);
        let i0 = Math.floor(ta / per), i1 = Math.max(i0 + 1, Math.ceil(tb / per));
        if (i1 <= 0 || i0 >= w.min.length) continue;
        i0 = Math.max(0, i0); i1 = Math.min(w.min.length, i1);
        let lo = 0, hi = 0;
        for (let i = i0; i < i1; i++) { if (w.min[i] < lo) lo = w.min[i]; if (w.max[i] > hi) hi = w.max[i]; }
        ctx.fillRect(px, mid - hi * amp, 1, Math.max(1, (hi - lo) * amp));
      }
    }
    const every = Math.max(1, Math.ceil(4 / (this.pxs * 0.5)));
    ctx.strokeStyle = "rgba(255,255,255,.18)"; ctx.lineWidth = 1;
    a.beats.forEach((b, i) => { if (b >= tA && b <= tB && i % every === 0) { ctx.beginPath(); ctx.moveTo(this.x(b), 0); ctx.lineTo(this.x(b), MUSIC_H); ctx.stroke(); } });
    ctx.strokeStyle = "rgba(255,210,120,.55)"; ctx.lineWidth = 1.5;
    (a.downbeats || []).forEach((b) => { if (b >= tA && b <= tB) { ctx.beginPath(); ctx.moveTo(this.x(b), 0); ctx.lineTo(this.x(b), MUSIC_H); ctx.stroke(); } });
    const mel = a.melody || [];
    if (mel.length) {
      const ps = mel.map((n) => n[2]);
      const lo = Math.min(...ps), hi = Math.max(...ps) + 1;
      ctx.fillStyle = "#8fd18f";
      for (const [s, dur, p] of mel) {
        if (s + dur < tA || s > tB) continue;
        ctx.fillRect(this.x(s), MUSIC_H - 6 - ((p - lo) / (hi - lo)) * 16, Math.max(1.5, dur * this.pxs), 2);
      }
    }
    ctx.restore();
  }
  drawAxis(tA, tB) {
    const { ctx } = this, W = this.cv.width, y = MUSIC_H;
    ctx.fillStyle = "#111318"; ctx.fillRect(0, y, W, AXIS_H);
    ctx.fillStyle = "#889"; ctx.font = "11px sans-serif"; ctx.fillText("time (s) · bar", 8, y + 15);
    const steps = [0.1, 0.25, 0.5, 1, 2, 5, 10, 15, 30, 60, 120];
    const step = steps.find((s) => s * this.pxs >= 70) || 300;
    ctx.save(); ctx.beginPath(); ctx.rect(LABEL_W, y, W - LABEL_W, AXIS_H); ctx.clip();
    ctx.strokeStyle = "#556"; ctx.fillStyle = "#bbc";
    for (let t = Math.ceil(tA / step) * step; t <= tB; t += step) {
      const x = this.x(t);
      ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(x, y + 6); ctx.stroke();
      ctx.fillText(step < 1 ? t.toFixed(2) : t.toFixed(0) + " s", x + 2, y + 11);
    }
    const bars = (this.analysis && this.analysis.downbeats) || [];
    const barEvery = Math.max(1, Math.ceil(40 / Math.max(1e-6, (bars.length > 1 ? (bars[1] - bars[0]) : 1) * this.pxs)));
    ctx.fillStyle = "#e8c07a";
    bars.forEach((b, i) => { if (b >= tA && b <= tB && i % barEvery === 0) ctx.fillText(String(i + 1), this.x(b) + 2, y + 21); });
    ctx.restore();
  }
  drawLanes(tA, tB, only = null) {
    const { ctx } = this, W = this.cv.width;
    const p = this.perf;
    let gy = -1;
    this.lanes.forEach((lane, k) => {
      const j = lane.joint;
      if (only && !only.has(j.name)) return;
      if (!only && lane.y - GROUP_H !== gy && (k === 0 || this.lanes[k - 1].group !== lane.group)) {
        gy = lane.y - GROUP_H;
        ctx.fillStyle = "#20242c"; ctx.fillRect(0, gy, W, GROUP_H);
        ctx.fillStyle = "#9ab"; ctx.font = "bold 11px sans-serif"; ctx.fillText(lane.group, 8, gy + 12);
      }
      ctx.fillStyle = k % 2 ? "#181b21" : "#1a1d24"; ctx.fillRect(0, lane.y, W, lane.h);
      ctx.fillStyle = "#ccd"; ctx.font = "12px sans-serif"; ctx.fillText(j.name, 8, lane.y + 20);
      ctx.fillStyle = "#778"; ctx.font = "10px sans-serif";
      ctx.fillText(`${j.min.toFixed(0)}..${j.max.toFixed(0)}°`, 8, lane.y + 34);
      ctx.save(); ctx.beginPath(); ctx.rect(LABEL_W, lane.y, W - LABEL_W, lane.h); ctx.clip();
      // the band the joint may move in; outside it (the lane's edge) the gate refuses
      ctx.fillStyle = "rgba(255,255,255,.035)"; ctx.fillRect(LABEL_W, this.vy(lane, j.max), W, this.vy(lane, j.min) - this.vy(lane, j.max));
      ctx.strokeStyle = "rgba(224,93,93,.45)"; ctx.setLineDash([3, 3]);
      for (const v of [j.min, j.max]) { const y = this.vy(lane, v); ctx.beginPath(); ctx.moveTo(LABEL_W, y); ctx.lineTo(W, y); ctx.stroke(); }
      ctx.setLineDash([]);
      ctx.strokeStyle = "rgba(255,255,255,.12)"; const hy = this.vy(lane, j.home); ctx.beginPath(); ctx.moveTo(LABEL_W, hy); ctx.lineTo(W, hy); ctx.stroke();
      const col = COLORS[k % COLORS.length];
      // the commanded trajectory (the server's preview), decimated to one point per pixel
      if (p && p.t.length && !(this.drag && this.drag.kind === "key" && this.drag.moved)) {
        const ji = p.joints.indexOf(j.name);
        if (ji >= 0) {
          let i = Math.max(0, lowerBound(p.t, tA) - 1);
          const stepF = Math.max(1, Math.floor((p.t.length / Math.max(1, p.t[p.t.length - 1])) / this.pxs));
          ctx.strokeStyle = col; ctx.globalAlpha = 0.55; ctx.lineWidth = 1.2; ctx.beginPath();
          let first = true;
          for (; i < p.t.length; i += stepF) {
            const x = this.x(p.t[i]), y = this.vy(lane, p.q[i][ji]);
            first ? ctx.moveTo(x, y) : ctx.lineTo(x, y); first = false;
            if (p.t[i] > tB) break;
          }
          ctx.stroke(); ctx.globalAlpha = 1;
        }
      }
      // keyframes, and (while dragging) the straight path through them
      const keys = [];
      ctx.fillStyle = col;
      for (let i = Math.max(0, this.firstCueAt(tA) - 1); i < this.cues.length; i++) {
        const c = this.cues[i];
        if (j.name in c.targets) {
          if (derived(c)) ctx.fillRect(this.x(c.t) - 1, this.vy(lane, c.targets[j.name]) - 1, 2, 2);
          else keys.push(i);
        }
        if (c.t > tB) break;
      }
      if (this.drag && this.drag.kind === "key" && this.drag.moved) {
        ctx.strokeStyle = col; ctx.setLineDash([4, 3]); ctx.beginPath();
        keys.forEach((i, n) => { const c = this.cues[i]; const x = this.x(c.t), y = this.vy(lane, c.targets[j.name]); n ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
        ctx.stroke(); ctx.setLineDash([]);
      }
      const dense = keys.length > (W - LABEL_W) / 3;
      for (const i of keys) {
        const c = this.cues[i];
        const x = this.x(c.t), y = this.vy(lane, c.targets[j.name]);
        const sel = this.selected.has(`${i}:${j.name}`);
        const late = this.lateCues.has(i) || (sel && this.unreachable(i, j.name));
        if (dense && !sel && !late) { ctx.fillStyle = col; ctx.fillRect(x - 1, y - 1, 2, 2); continue; }
        ctx.beginPath(); ctx.moveTo(x, y - 4.5); ctx.lineTo(x + 4.5, y); ctx.lineTo(x, y + 4.5); ctx.lineTo(x - 4.5, y); ctx.closePath();
        ctx.fillStyle = sel ? "#fff" : col; ctx.fill();
        if (c.cause && c.cause.kind === "edited") { ctx.strokeStyle = "#fff"; ctx.lineWidth = 1; ctx.stroke(); }
        if (late) { ctx.strokeStyle = "#ff5050"; ctx.lineWidth = 2; ctx.beginPath(); ctx.arc(x, y, 7, 0, 7); ctx.stroke(); ctx.lineWidth = 1; }
      }
      ctx.restore();
    });
  }
}

function derived(c) { return !!(c.cause && c.cause.kind === "interpolated"); }

// the thesis's sigmoid over w = -5..5 (eq. 5.9), rescaled to run exactly from 0 to 1
function normalizedLogistic(u) {
  u = Math.min(1, Math.max(0, u));
  const lo = 1 / (1 + Math.exp(5)), hi = 1 / (1 + Math.exp(-5));
  return (1 / (1 + Math.exp(-(-5 + 10 * u))) - lo) / (hi - lo);
}

// Kochanek-Bartels tangents (tension = continuity = bias = 0, uneven spacing; Kochanek and
// Bartels 1984) leaving key a and arriving at key b, scaled to the segment a..b
function kbTangents(p, t, a, b) {
  const tangent = (i, side) => {
    if (i <= 0) return p[1] - p[0];
    if (i >= p.length - 1) return p[p.length - 1] - p[p.length - 2];
    const mid = ((p[i] - p[i - 1]) + (p[i + 1] - p[i])) / 2;
    const n0 = t[i] - t[i - 1], n1 = t[i + 1] - t[i];
    return side === "out" ? (mid * 2 * n1) / (n0 + n1) : (mid * 2 * n0) / (n0 + n1);
  };
  return [tangent(a, "out"), tangent(b, "in")];
}

function hermite(p0, p1, m0, m1, s) {
  return (2 * s ** 3 - 3 * s ** 2 + 1) * p0 + (s ** 3 - 2 * s ** 2 + s) * m0 + (-2 * s ** 3 + 3 * s ** 2) * p1 + (s ** 3 - s ** 2) * m1;
}

function lowerBound(arr, v) {
  let lo = 0, hi = arr.length;
  while (lo < hi) { const m = (lo + hi) >> 1; if (arr[m] < v) lo = m + 1; else hi = m; }
  return lo;
}
