// melomotion studio front end: library, scenario editor, song timeline, 3D watch view, perform.
// Plain ES modules, no build step; three.js (MIT) is vendored under vendor/three.
import { Editor } from "/static/editor.js";

const $ = (id) => document.getElementById(id);
const SAVED = "melomotion.editor";
// The studio's token comes in the printed URL; the server keeps it as a SameSite=Strict cookie,
// so API calls, audio and download links carry it without it appearing in the page.
if (new URLSearchParams(location.search).has("token")) history.replaceState(null, "", "/");
const api = async (path, opts = {}) => {
  const headers = { ...(opts.headers || {}) };
  const r = await fetch(path, { ...opts, headers, credentials: "same-origin" });
  if (r.status === 401) status("Open the URL printed by 'melomotion studio' (it carries this run's token).", true);
  const type = r.headers.get("content-type") || "";
  const body = type.includes("json") ? await r.json() : await r.text();
  if (!r.ok) throw Object.assign(new Error(body.error || body.detail || r.statusText), { body, status: r.status });
  return body;
};
const state = { robots: [], robot: null, gestures: [], scenario: [], song: null, analysis: null, perf: null, model: null, options: {}, drive: null, drivePose: {}, liveUntil: 0 };
let editor = null;
const status = (msg, bad = false) => { $("status").textContent = msg; $("status").style.color = bad ? "#ff7b6b" : "#9c9"; };

// ---- library -------------------------------------------------------------------------------
function previewCanvas(g) {
  const c = document.createElement("canvas");
  c.width = 80; c.height = 50;
  const ctx = c.getContext("2d");
  const joints = Object.keys(g.poses[0] || {});
  let k = 0;
  const draw = () => {
    const pose = g.poses[Math.floor(k / 20) % g.poses.length] || {};
    ctx.clearRect(0, 0, 80, 50);
    joints.forEach((j, i) => {
      const v = pose[j] || 0;
      const x = 8 + (i * 64) / Math.max(joints.length, 1);
      ctx.strokeStyle = "#e8a33d"; ctx.lineWidth = 3;
      ctx.beginPath(); ctx.moveTo(x, 45);
      ctx.lineTo(x + 12 * Math.sin((v * Math.PI) / 180), 45 - 30 * Math.cos((v * Math.PI) / 180)); ctx.stroke();
    });
    k++;
  };
  draw();
  setInterval(draw, 50);
  return c;
}

function renderLibrary() {
  const lib = $("library");
  lib.innerHTML = "";
  const cats = {};
  for (const g of state.gestures) (cats[g.category] ||= []).push(g);
  for (const [cat, list] of Object.entries(cats)) {
    const h = document.createElement("div"); h.className = "category"; h.textContent = cat; lib.appendChild(h);
    for (const g of list) {
      const card = document.createElement("div");
      card.className = "gesture"; card.dataset.gesture = g.name; card.title = `${g.description || g.name} (${g.strokes} strokes)`;
      card.appendChild(previewCanvas(g));
      const label = document.createElement("span"); label.textContent = g.name; card.appendChild(label);
      card.addEventListener("click", () => { state.scenario.push({ gesture: g.name, repeat: 1, invert: false }); renderScenario(); });
      lib.appendChild(card);
    }
  }
}

// ---- scenario editor -----------------------------------------------------------------------
let dragFrom = null;
function renderScenario(badItem = null) {
  const ol = $("scenario-list");
  ol.innerHTML = "";
  state.scenario.forEach((item, i) => {
    const li = document.createElement("li");
    li.draggable = true; li.dataset.index = i;
    if (i === badItem) li.classList.add("invalid");
    li.innerHTML = `<span class="name">${item.gesture}</span>
      <label>×<input type="number" min="1" max="100" value="${item.repeat}"></label>
      <label><input type="checkbox" ${item.invert ? "checked" : ""}> invert</label>
      <button class="remove" title="remove">✕</button>`;
    li.querySelector("input[type=number]").addEventListener("change", (e) => { item.repeat = Math.max(1, parseInt(e.target.value) || 1); });
    li.querySelector("input[type=checkbox]").addEventListener("change", (e) => { item.invert = e.target.checked; });
    li.querySelector(".remove").addEventListener("click", () => { state.scenario.splice(i, 1); renderScenario(); });
    li.addEventListener("dragstart", () => { dragFrom = i; });
    li.addEventListener("dragover", (e) => e.preventDefault());
    li.addEventListener("drop", (e) => {
      e.preventDefault();
      if (dragFrom === null || dragFrom === i) return;
      const [moved] = state.scenario.splice(dragFrom, 1);
      state.scenario.splice(i, 0, moved); dragFrom = null; renderScenario();
    });
    ol.appendChild(li);
  });
}

function scenarioBody() {
  return { robot: state.robot, sequence: state.scenario.map((s) => (s.repeat === 1 && !s.invert ? s.gesture : { gesture: s.gesture, repeat: s.repeat, invert: s.invert })) };
}

async function saveScenario() {
  const name = $("scenario-name").value.trim();
  $("scenario-error").textContent = "";
  try {
    await api(`/api/scenarios/${encodeURIComponent(name)}`, { method: "PUT", headers: { "Content-Type": "application/json" }, body: JSON.stringify(scenarioBody()) });
    status(`saved scenario ${name}`); renderScenario(); await listScenarios();
  } catch (e) {
    $("scenario-error").textContent = e.message;
    renderScenario(e.body && Number.isInteger(e.body.item) ? e.body.item : null);
  }
}

async function listScenarios() {
  const names = await api("/api/scenarios");
  const sel = $("scenario-select");
  sel.innerHTML = '<option value="">(saved scenarios)</option>' + names.map((n) => `<option>${n}</option>`).join("");
}

async function loadScenario() {
  const name = $("scenario-select").value;
  if (!name) return;
  const sc = await api(`/api/scenarios/${encodeURIComponent(name)}`);
  state.scenario = (sc.sequence || []).map((s) => (typeof s === "string" ? { gesture: s, repeat: 1, invert: false } : { gesture: s.gesture, repeat: s.repeat || 1, invert: !!s.invert }));
  $("scenario-name").value = name;
  renderScenario(); status(`loaded scenario ${name}`);
}

// ---- songs and timeline --------------------------------------------------------------------
async function listSongs(select) {
  const names = await api("/api/songs");
  $("song").innerHTML = '<option value="">(none)</option>' + names.map((n) => `<option>${n}</option>`).join("");
  if (select) $("song").value = select;
  return names;
}

async function chooseSong(name) {
  state.song = name || null; state.analysis = null;
  let wave = null;
  if (name) {
    state.analysis = await api(`/api/songs/${encodeURIComponent(name)}/analysis`);
    $("audio").src = `/api/songs/${encodeURIComponent(name)}/audio`;
    status(`${name}: ${state.analysis.duration_s.toFixed(1)} s, ${state.analysis.tempo.toFixed(0)} bpm`);
    const buckets = Math.min(40000, Math.max(2000, Math.round(state.analysis.duration_s * 100)));
    try { wave = await api(`/api/songs/${encodeURIComponent(name)}/waveform?buckets=${buckets}`); } catch (e) { wave = null; }
  } else $("audio").removeAttribute("src");
  if ($("song").value !== (name || "")) $("song").value = name || "";
  showTracks(state.analysis);
  editor.setAnalysis(state.analysis, wave);
}

function showTracks(a) {
  const table = $("tracks");
  table.replaceChildren();
  const row = (cells, tag) => {
    const tr = document.createElement("tr");
    for (const c of cells) { const td = document.createElement(tag); td.textContent = c; tr.appendChild(td); }
    table.appendChild(tr);
  };
  if (!a || !a.tracks) { row(["Choose or upload a song to see its tracks."], "td"); $("melody-reason").textContent = ""; return; }
  row(["track", "name", "channel", "instrument", "notes", "pitch range", "median", "melody"], "th");
  for (const t of a.tracks.tracks) {
    row([t.index, t.name || "-", t.channel ?? "-", t.instrument, t.notes, `${t.lowest}..${t.highest}`,
         t.median_pitch, t.melody ? "melody" : ""], "td");
  }
  $("melody-reason").textContent = `Melody: track ${a.tracks.melody.track} (${a.tracks.melody.reason}).`;
}

async function upload(file) {
  try {
    const r = await api(`/api/songs?name=${encodeURIComponent(file.name)}`, { method: "POST", headers: { "Content-Type": "application/octet-stream" }, body: file });
    await listSongs(r.name); await chooseSong(r.name);
  } catch (e) { status(e.message, true); }
}

function duration() { return editor ? editor.duration() : 1; }

// ---- playback ------------------------------------------------------------------------------
let clock = { playing: false, start: 0, offset: 0 };
const rate = () => parseFloat($("rate").value) || 1;
function currentTime() {
  const audio = $("audio");
  if (state.song && audio.src && !isNaN(audio.duration)) return audio.currentTime;
  return clock.playing ? clock.offset + ((performance.now() - clock.start) / 1000) * rate() : clock.offset;
}
function play() {
  const audio = $("audio");
  audio.playbackRate = rate();
  if (state.song && audio.src) { audio.play().catch(() => {}); }
  clock = { playing: true, start: performance.now(), offset: clock.offset };
  recording = false;
}
function pause() {
  $("audio").pause();
  clock = { playing: false, start: 0, offset: currentTime() };
}
function seekTo(t) {
  const audio = $("audio");
  if (state.song && audio.src && !isNaN(audio.duration)) audio.currentTime = t;
  clock = { playing: clock.playing, start: performance.now(), offset: t };
  if (editor) editor.dirty = true;
}
function seek(frac) { seekTo(frac * duration()); }

function poseAt(t) {
  const p = state.perf;
  if (!p || !p.t.length) return null;
  let i = 0, j = p.t.length - 1;
  while (i < j) { const m = (i + j) >> 1; if (p.t[m] < t) i = m + 1; else j = m; }
  const out = {};
  p.joints.forEach((name, k) => { out[name] = p.q[i][k]; });
  return out;
}

// ---- the 3D robot (three.js) or a 2D fallback ----------------------------------------------
let view = null;
async function buildView() {
  const host = $("view");
  host.innerHTML = "";
  state.model = await api(`/api/robots/${state.robot}/model`);
  try {
    const THREE = await import("/static/vendor/three/three.module.min.js");
    const { OrbitControls } = await import("/static/vendor/three/OrbitControls.js");
    const renderer = new THREE.WebGLRenderer({ antialias: true });
    renderer.setSize(host.clientWidth, host.clientHeight);
    host.appendChild(renderer.domElement);
    const scene = new THREE.Scene(); scene.background = new THREE.Color(0x15171c);
    const camera = new THREE.PerspectiveCamera(40, host.clientWidth / host.clientHeight, 0.01, 10);
    const big = state.robot === "khr1";
    camera.position.set(big ? 0.55 : 0.35, big ? 0.45 : 0.3, big ? -0.55 : -0.35);  // in front (MuJoCo +y)
    const controls = new OrbitControls(camera, renderer.domElement);
    controls.target.set(0, big ? 0.25 : 0.1, 0); controls.update();
    controls.addEventListener("change", () => { if (view) view.stale = true; });
    scene.add(new THREE.HemisphereLight(0xffffff, 0x333344, 2.2));
    const grid = new THREE.GridHelper(1, 20, 0x445, 0x333); scene.add(grid);
    const root = new THREE.Group(); root.rotation.x = -Math.PI / 2; scene.add(root);  // MuJoCo is z-up
    const joints = {};
    const mat = (rgba) => { const c = (rgba || "0.8 0.8 0.8 1").split(" ").map(Number); return new THREE.MeshStandardMaterial({ color: new THREE.Color(c[0], c[1], c[2]) }); };
    const addGeom = (parent, g) => {
      const size = (g.size || "0.01").split(" ").map(Number);
      let mesh = null;
      if (g.type === "box") mesh = new THREE.Mesh(new THREE.BoxGeometry(size[0] * 2, size[1] * 2, size[2] * 2), mat(g.rgba));
      else if (g.type === "sphere") mesh = new THREE.Mesh(new THREE.SphereGeometry(size[0], 16, 12), mat(g.rgba));
      else if (g.type === "cylinder" || g.type === "capsule") {
        let a = [0, 0, -size[1]], b = [0, 0, size[1]];
        if (g.fromto) { const f = g.fromto.split(" ").map(Number); a = f.slice(0, 3); b = f.slice(3); }
        const va = new THREE.Vector3(...a), vb = new THREE.Vector3(...b);
        const len = va.distanceTo(vb);
        const geo = g.type === "capsule" ? new THREE.CapsuleGeometry(size[0], len, 6, 12) : new THREE.CylinderGeometry(size[0], size[0], len, 20);
        mesh = new THREE.Mesh(geo, mat(g.rgba));
        mesh.position.copy(va.clone().add(vb).multiplyScalar(0.5));
        mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), vb.clone().sub(va).normalize());
      }
      if (!mesh) return;
      if (g.pos && g.type !== "capsule" && g.type !== "cylinder") mesh.position.set(...g.pos.split(" ").map(Number));
      parent.add(mesh);
    };
    const addBody = (parent, b) => {
      const g = new THREE.Group();
      g.position.set(...b.pos);
      g.quaternion.set(b.quat[1], b.quat[2], b.quat[3], b.quat[0]);
      parent.add(g);
      let inner = g;
      for (const j of b.joints) {
        const jg = new THREE.Group(); inner.add(jg); inner = jg;
        joints[j.name] = { group: jg, axis: new THREE.Vector3(...j.axis).normalize() };
      }
      b.geoms.forEach((geom) => addGeom(inner, geom));
      b.children.forEach((c) => addBody(inner, c));
    };
    (state.model.bodies || []).forEach((b) => addBody(root, b));
    view = {
      kind: "3d",
      set(pose) { for (const [n, v] of Object.entries(pose)) if (joints[n]) joints[n].group.quaternion.setFromAxisAngle(joints[n].axis, (v * Math.PI) / 180); },
      render() { renderer.render(scene, camera); },
    };
  } catch (err) {
    const c = document.createElement("canvas"); c.width = host.clientWidth; c.height = host.clientHeight; host.appendChild(c);
    const ctx = c.getContext("2d");
    view = {
      kind: "2d", pose: {},
      set(pose) { this.pose = pose; },
      render() {
        ctx.fillStyle = "#15171c"; ctx.fillRect(0, 0, c.width, c.height);
        const names = Object.keys(this.pose);
        names.forEach((n, i) => {
          const x = 30 + (i * (c.width - 60)) / Math.max(names.length - 1, 1), v = this.pose[n];
          ctx.strokeStyle = "#e8a33d"; ctx.lineWidth = 4; ctx.beginPath(); ctx.moveTo(x, c.height - 30);
          ctx.lineTo(x + 60 * Math.sin((v * Math.PI) / 180), c.height - 30 - 120 * Math.cos((v * Math.PI) / 180)); ctx.stroke();
        });
      },
    };
  }
  view.stale = true;
  $("view").dataset.renderer = view.kind;
}

function homePose() {
  return Object.fromEntries((state.robots.find((r) => r.name === state.robot)?.joints || []).map((j) => [j.name, j.home]));
}
let lastPoseKey = "";
function frame() {
  let t = currentTime();
  if (editor.loop && editor.region && clock.playing && t >= editor.region[1]) { seekTo(editor.region[0]); t = editor.region[0]; }
  $("time").textContent = `${t.toFixed(2)} s`;
  const T = duration();
  if (document.activeElement !== $("seek")) $("seek").value = Math.round((t / T) * 1000);
  const live = performance.now() < state.liveUntil;
  const reported = state.drive && state.drive.pose;
  const pose = live ? { ...homePose(), ...(reported || {}), ...state.drivePose } : poseAt(t) || homePose();
  const poseKey = JSON.stringify(pose);
  if (view && (poseKey !== lastPoseKey || view.stale)) { view.set(pose); view.render(); view.stale = false; lastPoseKey = poseKey; }
  const moved = Object.entries(pose).filter(([, v]) => Math.abs(v) > 0.05).slice(0, 6);
  $("pose").textContent = moved.map(([n, v]) => `${n} ${v.toFixed(1)}°`).join("  ") || "home";
  $("pose").dataset.pose = poseKey;
  if (clock.playing || editor.dirty || editor.drag) editor.draw();
  requestAnimationFrame(frame);
}

// ---- generate, perform ---------------------------------------------------------------------
function optionValues() {
  const out = {};
  for (const el of document.querySelectorAll("#options [data-option]")) {
    const v = el.value.trim();
    if (v === "") continue;
    out[el.dataset.option] = el.dataset.kind === "number" ? Number(v) : v;
  }
  return out;
}

function requestBody() {
  const body = { robot: state.robot, mode: $("mode").value, preset: $("preset").value, song: state.song, scenario: scenarioBody(), ...optionValues() };
  if ($("analyzer").value) body.analyzer = $("analyzer").value;
  return body;
}

function showPerformance(preview, opts = {}) {
  state.perf = preview;
  const id = preview.id;
  $("dl-json").href = `/api/performances/${id}`; $("dl-csv").href = `/api/performances/${id}/csv`; $("dl-mp4").href = `/api/performances/${id}/mp4`;
  editor.setPerformance(preview, opts);
  localStorage.setItem(SAVED, JSON.stringify({ pid: id, song: state.song, robot: state.robot }));
  $("editor").dataset.pid = id;
}

async function generate() {
  status("generating ...");
  try {
    const preview = await api("/api/performances", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(requestBody()) });
    showPerformance(preview);
    status(`performance ${preview.id}: ${preview.cues} cues, ${preview.duration_s.toFixed(1)} s`);
    seek(0);
  } catch (e) { status(e.message, true); }
}

// ---- editing: autosave, save, regenerate ----------------------------------------------------
let saveTimer = null, saving = null, edits = 0, savedEdits = 0;
const editStatus = (msg, bad = false) => { $("edit-status").textContent = msg; $("edit-status").style.color = bad ? "#ff7b6b" : "#9c9"; };
function edited(reason) {
  edits++;
  editor.dirty = true;
  $("editor").dataset.edits = String(edits);
  editStatus(`${reason}: unsaved`);
  clearTimeout(saveTimer);
  saveTimer = setTimeout(save, 700);
}
async function save() {
  clearTimeout(saveTimer);
  if (!state.perf) return;
  if (saving) { await saving; if (savedEdits === edits) return; }
  const mark = edits;
  const body = JSON.stringify({ cues: editor.cues, locks: editor.locks });
  saving = (async () => {
    try {
      const preview = await api(`/api/performances/${state.perf.id}`, { method: "PUT", headers: { "Content-Type": "application/json" }, body });
      savedEdits = mark;
      state.perf = { ...preview, cue_list: undefined };
      editor.perf = preview;
      if (mark === edits) editor.lateCues = new Set((preview.late || []).map((l) => l.cue));
      editor.dirty = true;
      const late = (preview.late || []).length;
      editStatus(`saved${late ? ` · ${late} cue${late > 1 ? "s" : ""} the servos cannot make in time (red rings)` : ""}`, late > 0);
      $("editor").dataset.saved = String(mark);
    } catch (e) { editStatus(e.message, true); }
  })();
  await saving;
  saving = null;
  if (savedEdits !== edits) saveTimer = setTimeout(save, 200);
}
async function regenerate() {
  if (!state.perf) return editStatus("generate a performance first", true);
  try {
    editStatus("regenerating ...");
    const before = editor.snapshot();
    const body = { ...requestBody(), cues: editor.cues, locks: editor.locks };
    const preview = await api(`/api/performances/${state.perf.id}/regenerate`, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    editor.undoStack.push(before); editor.redoStack = [];
    showPerformance(preview, { keepHistory: true });
    edits++; savedEdits = edits; $("editor").dataset.saved = String(edits); $("editor").dataset.edits = String(edits);
    editStatus(`regenerated: ${preview.cues} cues, ${editor.locks.length} locked region(s) kept`);
  } catch (e) { editStatus(e.message, true); }
}

// ---- options --------------------------------------------------------------------------------
const OPTION_HELP = {
  tempo: "--tempo BPM", track: "--track N / --tracks melody=N", beat_track: "--tracks beat=M", idle: "--idle",
  seed: "--seed", factor: "--factor", blend: "--blend", overlap: "--overlap", spacing: "--spacing",
};
const OPTION_CHOICES = { idle: ["none", "breathing"], blend: ["none", "sigmoid"] };
function renderOptions() {
  const host = $("options");
  const kept = optionValues();
  host.replaceChildren();
  const opts = state.options[$("mode").value] || {};
  for (const [name, def] of Object.entries(opts)) {
    if (name === "preset" || name === "analyzer") continue; // in the header
    const label = document.createElement("label");
    label.title = `${name} (${OPTION_HELP[name] || name}); default ${def ?? "from the song"}`;
    label.append(`${name} `);
    let el;
    if (OPTION_CHOICES[name]) {
      el = document.createElement("select");
      for (const c of OPTION_CHOICES[name]) { const o = document.createElement("option"); o.textContent = c; el.appendChild(o); }
      el.value = kept[name] ?? def;
    } else {
      el = document.createElement("input");
      el.type = "number"; el.step = "any"; el.dataset.kind = "number";
      el.placeholder = def === null ? "song's" : String(def);
      if (kept[name] !== undefined) el.value = kept[name];
    }
    el.dataset.option = name; el.id = `opt-${name}`;
    label.appendChild(el);
    const small = document.createElement("small"); small.textContent = OPTION_HELP[name] || ""; label.appendChild(small);
    host.appendChild(label);
  }
}

// ---- live drive -----------------------------------------------------------------------------
let recording = false, drivePending = null, driveBusy = false, drivePoll = null;
let driveSession = 0; // answers from a session that has ended (STOP, disconnect) are dropped
function renderSliders() {
  const host = $("sliders");
  host.replaceChildren();
  const robot = state.robots.find((r) => r.name === state.robot);
  if (!robot) return;
  let group = null;
  for (const j of robot.joints) {
    if (j.group !== group) { group = j.group; const h = document.createElement("h3"); h.textContent = group || "joints"; host.appendChild(h); }
    const label = document.createElement("label");
    const name = document.createElement("span"); name.textContent = j.name;
    const input = document.createElement("input");
    Object.assign(input, { type: "range", min: j.min, max: j.max, step: 0.5, value: j.home });
    input.dataset.joint = j.name;
    const out = document.createElement("output"); out.textContent = `${j.home.toFixed(1)}°`;
    input.addEventListener("input", () => {
      const v = parseFloat(input.value);
      out.textContent = `${v.toFixed(1)}°`;
      state.drivePose[j.name] = v;
      state.liveUntil = performance.now() + 3000;
      if (state.drive && state.drive.state === "driving") sendDrive();
      if ($("drive-record").checked && clock.playing && editor.perf) {
        if (!recording) { editor.remember(); recording = true; }
        editor.setKey(j.name, currentTime(), v);
        edited("recorded");
      }
    });
    label.append(name, input, out);
    host.appendChild(label);
  }
}
async function sendDrive() {
  drivePending = { ...state.drivePose };
  if (driveBusy) return;
  driveBusy = true;
  try {
    while (drivePending) {
      const pose = drivePending; drivePending = null;
      const mine = driveSession;
      const answer = await api("/api/drive/pose", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify({ pose }) });
      if (mine !== driveSession) break;
      state.drive = answer;
      showDrive();
    }
  } catch (e) { $("drive-status").textContent = e.message; }
  driveBusy = false;
}
function showDrive() {
  const d = state.drive || { state: "idle" };
  $("drive-status").textContent = d.state === "driving" ? `driving ${d.driver}: ${d.sent} poses sent${d.clamped ? `, ${d.clamped} clamped to limits` : ""}` : "not connected";
  $("drive-status").dataset.state = d.state;
  if (d.pose) $("drive-status").dataset.pose = JSON.stringify(d.pose);
}
async function connectDrive() {
  try {
    const mine = ++driveSession;
    state.drive = await api("/api/drive", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify({ robot: state.robot, driver: $("driver").value, port: $("port").value || null }) });
    showDrive();
    clearInterval(drivePoll);
    let tick = 0;
    drivePoll = setInterval(async () => {
      // every 10 ms while the sliders move, every 250 ms otherwise
      if (driveBusy || (performance.now() > state.liveUntil && tick++ % 25)) return;
      try {
        const answer = await api("/api/drive");
        if (mine !== driveSession) return;
        state.drive = answer; showDrive();
        if (state.drive.state !== "driving") clearInterval(drivePoll);
      } catch (e) { clearInterval(drivePoll); }
    }, 10);
  } catch (e) { $("drive-status").textContent = e.message; }
}
async function disconnectDrive() {
  clearInterval(drivePoll); driveSession++;
  try { await api("/api/drive/stop", { method: "POST" }); } catch (e) { /* already closed */ }
  state.drive = null; showDrive();
}

async function perform() {
  if (!state.perf) return status("generate a performance first", true);
  try {
    const s = await api(`/api/performances/${state.perf.id}/play`, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify({ driver: $("driver").value, port: $("port").value || null }) });
    $("show-status").textContent = `show: ${s.state}`;
  } catch (e) { $("show-status").textContent = e.message; }
}
async function stopShow() {
  clearInterval(drivePoll); driveSession++; state.drive = null; showDrive();
  if (listenPoll) { clearInterval(listenPoll); listenPoll = null; setTimeout(async () => { try { showListen(await api("/api/listen")); } catch (e) { /* */ } }, 300); }
  const s = await api("/api/show/stop", { method: "POST" });
  $("show-status").textContent = `show: ${s.state}${s.reason ? " - " + s.reason : ""}`;
}

// ---- listen -----------------------------------------------------------------------------------
let listenPoll = null;
function pulse(report) {
  const c = $("pulse"), ctx = c.getContext("2d");
  const t = report && report.t, beats = (report && report.beats) || [];
  const since = beats.length ? Math.min(...beats.map((b) => (t >= b ? t - b : 9))) : 9;
  const glow = Math.max(0, 1 - since / 0.25);
  ctx.fillStyle = "#15171c"; ctx.fillRect(0, 0, c.width, c.height);
  ctx.fillStyle = `rgba(232,163,61,${0.15 + 0.85 * glow})`;
  ctx.beginPath(); ctx.arc(c.width / 2, c.height / 2, 10 + 8 * glow, 0, 7); ctx.fill();
}
function saidText(said, t) {  // the live path's latest word: rest, beat lost (and why), found
  if (said.kind === "count_in" && t > said.downbeat + 2) return "";  // the music has come in
  if (said.kind === "beat_lost" && said.pulse !== undefined) return "no steady pulse: swaying";
  if (said.kind === "beat_lost" && said.reason === "unclear") return "beat not clear: swaying";
  if (said.kind === "beat_lost") return "beat lost: swaying";
  if (said.kind === "count_in") return said.missed ? "counted in: too late for the downbeat" : `counted in: downbeat at ${said.downbeat.toFixed(1)} s`;
  return said.kind.replace("_", " ");
}
function showListen(r) {
  const word = (r.said || []).length ? saidText(r.said[r.said.length - 1], r.t) : "";
  const s = r.state === "listening"
    ? `listening: ${r.t.toFixed(1)} s, ${r.tempo_bpm ? r.tempo_bpm.toFixed(0) + " bpm" : "finding the beat"}, ${r.moves} moves, ${r.onsets || 0} onsets${r.pitch ? ", melody " + r.pitch : ""}${r.tempo_tapped ? ", tapped " + r.tempo_tapped.toFixed(0) : ""}${word ? " · " + word : ""}`
    : r.state === "idle" ? "not listening" : `${r.state}${r.error ? ": " + r.error : ""} (${r.moves || 0} moves)`;
  $("listen-status").textContent = s;
  $("listen-status").dataset.state = r.state;
  $("listen-status").dataset.moves = String(r.moves || 0);
  $("listen-status").dataset.onsets = String(r.onsets || 0);
  if (r.pitch) $("listen-status").dataset.pitch = r.pitch;
  if (r.tempo_bpm) $("listen-status").dataset.tempo = String(r.tempo_bpm);
  $("listen-status").dataset.taps = String(r.taps || 0);
  $("listen-status").dataset.breaths = String(r.breaths || 0);
  if (r.tempo_tapped) $("listen-status").dataset.tapped = String(r.tempo_tapped);
  if (r.pose && r.state === "listening") { state.drivePose = { ...r.pose }; state.liveUntil = performance.now() + 400; }
  showLevel(r);
  pulse(r);
}
function showLevel(r) {  // the input's level meter, and a quiet input said (raise the gain)
  const lv = r.level, text = $("listen-level-text");
  $("listen-level").value = lv ? Math.max(-60, Math.min(0, lv.peak_db)) : -60;
  if (!lv) { text.textContent = ""; delete text.dataset.peak; return; }
  text.dataset.peak = String(lv.peak_db);
  let s = `${lv.peak_db.toFixed(0)} dBFS`;
  if (r.auto_gain && lv.gain_db !== undefined) s += `, heard ${lv.gain_db >= 0 ? "+" : ""}${lv.gain_db.toFixed(0)} dB`;
  if (r.quiet) s += ` · input quiet (its loudest ${r.loudest_db.toFixed(0)} dBFS): raise the sound card's gain`;
  text.textContent = s;
  text.dataset.quiet = String(!!r.quiet);
}
async function startListen() {
  const device = $("listen-input").value === "device";
  if (!device && !state.song) return ($("listen-status").textContent = "choose a song first");
  const body = { robot: state.robot, driver: $("driver").value, port: $("port").value || null };
  if (device) Object.assign(body, { input: "device", device: $("listen-device").value.trim() || null, channel: parseInt($("listen-channel").value, 10) || 1 });
  else body.song = state.song;
  const tempo = parseFloat($("listen-tempo").value);
  if (Number.isFinite(tempo)) body.tempo = tempo;
  const countIn = parseInt($("listen-count-in").value, 10);
  if (countIn > 0) body.count_in = countIn;
  if ($("listen-idle").value !== "none") body.idle = $("listen-idle").value;
  if ($("listen-auto-gain").checked) body.auto_gain = true;
  try {
    const r = await api("/api/listen", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    const audio = $("audio");
    if (!device && audio.src) { audio.currentTime = 0; audio.play().catch(() => {}); }
    showListen(r);
    clearInterval(listenPoll);
    listenPoll = setInterval(async () => {
      try {
        const st = await api("/api/listen");
        showListen(st);
        if (st.state !== "listening") { clearInterval(listenPoll); listenPoll = null; $("audio").pause(); }
      } catch (e) { clearInterval(listenPoll); listenPoll = null; }
    }, 50);
  } catch (e) { $("listen-status").textContent = e.message; }
}
let inputs = [];  // the sound-card inputs there are (/api/inputs, as melomotion inputs lists them)
async function listInputs() {
  try {
    const r = await api("/api/inputs");
    inputs = r.audio || [];
    const list = $("listen-devices");
    list.replaceChildren(...inputs.map((d) => Object.assign(document.createElement("option"), { value: d.name, label: `${d.index}: ${d.name}, ${d.channels} channel${d.channels === 1 ? "" : "s"}${d.default ? " (default)" : ""}` })));
    const def = inputs.find((d) => d.default);
    $("listen-device").placeholder = def ? `default: ${def.name}` : "default";
    if (r.said) $("listen-status").textContent = r.said;
    fitChannel();
  } catch (e) { $("listen-status").textContent = e.message; }
}
function fitChannel() {  // the channel field bounded by the input named (or the default one)
  const name = $("listen-device").value.trim();
  const d = inputs.find((x) => (name ? x.name === name || String(x.index) === name : x.default));
  $("listen-channel").max = String(d ? d.channels : 64);
  if (d && parseInt($("listen-channel").value, 10) > d.channels) $("listen-channel").value = String(d.channels);
}
async function tapListen() {  // a beat tapped: the time is taken where the request arrives
  try {
    showListen(await api("/api/listen/tap", { method: "POST" }));
  } catch (e) { $("listen-status").textContent = e.message; }
}
async function stopListen() {
  clearInterval(listenPoll); listenPoll = null;
  $("audio").pause();
  try { showListen(await api("/api/listen/stop", { method: "POST" })); } catch (e) { $("listen-status").textContent = e.message; }
}

async function chooseRobot(name) {
  state.robot = name;
  if ($("robot").value !== name) $("robot").value = name;
  state.gestures = await api(`/api/robots/${name}/gestures`);
  state.drivePose = {};
  editor.setRobot(state.robots.find((r) => r.name === name));
  renderLibrary(); renderSliders(); await buildView();
}

async function restore() {
  // the last performance edited in this browser, as saved on the server
  let last = null;
  try { last = JSON.parse(localStorage.getItem(SAVED) || "null"); } catch (e) { last = null; }
  if (!last || !last.pid) return false;
  try {
    const preview = await api(`/api/performances/${last.pid}/preview`);
    if (preview.robot !== state.robot) await chooseRobot(preview.robot);
    if (last.song) await chooseSong(last.song);
    showPerformance(preview);
    status(`reopened performance ${preview.id}${preview.edited ? " (edited)" : ""}: ${preview.cues} cues`);
    return true;
  } catch (e) { localStorage.removeItem(SAVED); return false; }
}

function keys(e) {
  const tag = (document.activeElement && document.activeElement.tagName) || "";
  if (["INPUT", "SELECT", "TEXTAREA"].includes(tag) && document.activeElement.type !== "range") return;
  const mod = e.ctrlKey || e.metaKey;
  if (mod && e.key.toLowerCase() === "z") { e.preventDefault(); e.shiftKey ? editor.redo() : editor.undo(); }
  else if (mod && e.key.toLowerCase() === "y") { e.preventDefault(); editor.redo(); }
  else if (e.key === "Delete" || e.key === "Backspace") { if (editor.selected.size) { e.preventDefault(); editor.deleteSelected(); } }
  else if (e.key === "+" || e.key === "=") editor.zoom(1.5);
  else if (e.key === "-") editor.zoom(1 / 1.5);
  else if (e.key === " ") { e.preventDefault(); clock.playing ? pause() : play(); }
  else if (e.key.toLowerCase() === "t" && !mod && listenPoll && !e.repeat) tapListen();  // Tap
}

async function init() {
  editor = new Editor($("editor"), {
    now: currentTime,
    seek: seekTo,
    changed: edited,
    status: editStatus,
  });
  window.melomotionEditor = editor; // for the browser tests and the console
  state.robots = await api("/api/robots");
  state.options = await api("/api/options");
  $("robot").innerHTML = state.robots.map((r) => `<option>${r.name}</option>`).join("");
  $("robot").value = "khr1";
  await chooseRobot("khr1");
  const songs = await listSongs(); await listScenarios();
  renderOptions();
  $("robot").addEventListener("change", (e) => chooseRobot(e.target.value));
  $("song").addEventListener("change", (e) => chooseSong(e.target.value));
  $("mode").addEventListener("change", renderOptions);
  $("song-file").addEventListener("change", (e) => e.target.files[0] && upload(e.target.files[0]));
  $("generate").addEventListener("click", generate);
  $("save-scenario").addEventListener("click", saveScenario);
  $("load-scenario").addEventListener("click", loadScenario);
  $("play").addEventListener("click", play);
  $("pause").addEventListener("click", pause);
  $("seek").addEventListener("input", (e) => seek(e.target.value / 1000));
  $("mute").addEventListener("change", (e) => { $("audio").muted = e.target.checked; });
  $("rate").addEventListener("change", () => { $("audio").playbackRate = rate(); clock = { ...clock, start: performance.now(), offset: currentTime() }; });
  $("perform").addEventListener("click", perform);
  $("stop").addEventListener("click", stopShow);
  $("undo").addEventListener("click", () => editor.undo());
  $("redo").addEventListener("click", () => editor.redo());
  $("delete-keys").addEventListener("click", () => editor.deleteSelected());
  $("snap").addEventListener("change", (e) => { editor.snap = e.target.value; });
  $("interp").addEventListener("change", (e) => { if (!editor.setInterpolation(e.target.value)) editStatus("select keyframes first (click, or Shift-drag a box)", true); });
  $("zoom-in").addEventListener("click", () => editor.zoom(1.5));
  $("zoom-out").addEventListener("click", () => editor.zoom(1 / 1.5));
  $("zoom-fit").addEventListener("click", () => { editor.fit(); editor.dirty = true; });
  $("loop").addEventListener("change", (e) => { editor.loop = e.target.checked; editor.dirty = true; });
  $("lock").addEventListener("click", () => { if (!editor.lockRegion()) editStatus("drag on the music lane to select a region first", true); });
  $("unlock").addEventListener("click", () => editor.clearLocks());
  $("regenerate").addEventListener("click", regenerate);
  $("save").addEventListener("click", save);
  $("drive-connect").addEventListener("click", connectDrive);
  $("drive-disconnect").addEventListener("click", disconnectDrive);
  $("listen-start").addEventListener("click", startListen);
  $("listen-input").addEventListener("change", () => {
    const device = $("listen-input").value === "device";
    for (const el of document.querySelectorAll(".device-only")) el.hidden = !device;
    if (device) listInputs();
  });
  $("listen-device").addEventListener("input", fitChannel);
  $("listen-stop").addEventListener("click", stopListen);
  $("listen-tap").addEventListener("pointerdown", tapListen);  // on the press, not the release
  document.addEventListener("keydown", keys);
  window.addEventListener("resize", () => editor.layout());
  const reopened = await restore();
  if (!reopened && songs.length) {
    try { await chooseSong(songs.includes("mozart_k545.mid") ? "mozart_k545.mid" : songs[0]); } catch (e) { status(e.message, true); }
  }
  if (!reopened) status(`ready: ${state.song ? state.song + " is loaded; press Generate" : "choose or upload a song"}`);
  document.body.dataset.ready = "1";
  requestAnimationFrame(frame);
}
init().catch((e) => status(e.message, true));
