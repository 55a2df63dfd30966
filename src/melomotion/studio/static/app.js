// melomotion studio front end: library, scenario editor, song timeline, 3D watch view, perform.
// Plain ES modules, no build step; three.js (MIT) is vendored under vendor/three.
const $ = (id) => document.getElementById(id);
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
const state = { robots: [], robot: null, gestures: [], scenario: [], song: null, analysis: null, perf: null, model: null };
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
}

async function chooseSong(name) {
  state.song = name || null; state.analysis = null;
  if (name) {
    state.analysis = await api(`/api/songs/${encodeURIComponent(name)}/analysis`);
    $("audio").src = `/api/songs/${encodeURIComponent(name)}/audio`;
    status(`${name}: ${state.analysis.duration_s.toFixed(1)} s, ${state.analysis.tempo.toFixed(0)} bpm`);
  } else $("audio").removeAttribute("src");
  showTracks(state.analysis);
  drawTimeline();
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

function duration() {
  return Math.max(state.analysis ? state.analysis.duration_s : 0, state.perf ? state.perf.duration_s : 0, 1);
}

function drawTimeline() {
  const cv = $("timeline"), ctx = cv.getContext("2d");
  const W = cv.width, H = cv.height, T = duration();
  const x = (t) => (t / T) * W;
  ctx.fillStyle = "#15171c"; ctx.fillRect(0, 0, W, H);
  const a = state.analysis;
  if (a) {
    ctx.fillStyle = "rgba(120,160,220,.08)";
    a.phrases.forEach(([s, e], i) => { if (i % 2 === 0) ctx.fillRect(x(s), 0, x(e) - x(s), H); });
    ctx.fillStyle = "rgba(200,80,80,.15)";
    a.rests.forEach(([s, e]) => ctx.fillRect(x(s), 0, x(e) - x(s), H));
    ctx.strokeStyle = "rgba(255,255,255,.08)";
    a.beats.forEach((b) => { ctx.beginPath(); ctx.moveTo(x(b), 0); ctx.lineTo(x(b), H); ctx.stroke(); });
    ctx.fillStyle = "#6c8ebf";
    for (const [s, d, p, v] of a.notes) ctx.fillRect(x(s), H - ((p - 21) / 88) * H * 0.5 - 2, Math.max(1, x(s + d) - x(s)), 2);
  }
  const perf = state.perf;
  if (perf) {
    const colors = ["#e8a33d", "#5fb878", "#e05d5d", "#b48ce6", "#4cc3d9", "#f2d45c", "#ee8fc7", "#9bd"];
    perf.joints.forEach((j, k) => {
      ctx.strokeStyle = colors[k % colors.length]; ctx.lineWidth = 1.2; ctx.beginPath();
      perf.t.forEach((t, i) => { const y = H * 0.28 - (perf.q[i][k] / 180) * H * 0.25; i ? ctx.lineTo(x(t), y) : ctx.moveTo(x(t), y); });
      ctx.stroke();
    });
  }
  const t = currentTime();
  ctx.strokeStyle = "#fff"; ctx.lineWidth = 2; ctx.beginPath(); ctx.moveTo(x(t), 0); ctx.lineTo(x(t), H); ctx.stroke();
  cv.dataset.playhead = t.toFixed(3);
}

// ---- playback ------------------------------------------------------------------------------
let clock = { playing: false, start: 0, offset: 0 };
function currentTime() {
  const audio = $("audio");
  if (state.song && audio.src && !isNaN(audio.duration)) return audio.currentTime;
  return clock.playing ? clock.offset + (performance.now() - clock.start) / 1000 : clock.offset;
}
function play() {
  const audio = $("audio");
  if (state.song && audio.src) { audio.play().catch(() => {}); }
  clock = { playing: true, start: performance.now(), offset: clock.offset };
}
function pause() {
  $("audio").pause();
  clock = { playing: false, start: 0, offset: currentTime() };
}
function seek(frac) {
  const t = frac * duration();
  const audio = $("audio");
  if (state.song && audio.src && !isNaN(audio.duration)) audio.currentTime = t;
  clock = { playing: clock.playing, start: performance.now(), offset: t };
}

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
  $("view").dataset.renderer = view.kind;
}

function frame() {
  const t = currentTime();
  $("time").textContent = `${t.toFixed(2)} s`;
  const T = duration();
  if (document.activeElement !== $("seek")) $("seek").value = Math.round((t / T) * 1000);
  const pose = poseAt(t) || Object.fromEntries((state.robots.find((r) => r.name === state.robot)?.joints || []).map((j) => [j.name, j.home]));
  if (view) { view.set(pose); view.render(); }
  const moved = Object.entries(pose).filter(([, v]) => Math.abs(v) > 0.05).slice(0, 6);
  $("pose").textContent = moved.map(([n, v]) => `${n} ${v.toFixed(1)}°`).join("  ") || "home";
  $("pose").dataset.pose = JSON.stringify(pose);
  drawTimeline();
  requestAnimationFrame(frame);
}

// ---- generate, perform ---------------------------------------------------------------------
async function generate() {
  status("generating ...");
  try {
    const body = { robot: state.robot, mode: $("mode").value, preset: $("preset").value, song: state.song, scenario: scenarioBody() };
    if ($("analyzer").value) body.analyzer = $("analyzer").value;
    state.perf = await api("/api/performances", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    const id = state.perf.id;
    $("dl-json").href = `/api/performances/${id}`; $("dl-csv").href = `/api/performances/${id}/csv`; $("dl-mp4").href = `/api/performances/${id}/mp4`;
    status(`performance ${id}: ${state.perf.cues} cues, ${state.perf.duration_s.toFixed(1)} s`);
    seek(0);
  } catch (e) { status(e.message, true); }
}

async function perform() {
  if (!state.perf) return status("generate a performance first", true);
  try {
    const s = await api(`/api/performances/${state.perf.id}/play`, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify({ driver: $("driver").value, port: $("port").value || null }) });
    $("show-status").textContent = `show: ${s.state}`;
  } catch (e) { $("show-status").textContent = e.message; }
}
async function stopShow() {
  const s = await api("/api/show/stop", { method: "POST" });
  $("show-status").textContent = `show: ${s.state}${s.reason ? " - " + s.reason : ""}`;
}

async function chooseRobot(name) {
  state.robot = name;
  state.gestures = await api(`/api/robots/${name}/gestures`);
  renderLibrary(); await buildView();
}

async function init() {
  state.robots = await api("/api/robots");
  $("robot").innerHTML = state.robots.map((r) => `<option>${r.name}</option>`).join("");
  $("robot").value = "khr1";
  await chooseRobot("khr1");
  await listSongs(); await listScenarios();
  $("robot").addEventListener("change", (e) => chooseRobot(e.target.value));
  $("song").addEventListener("change", (e) => chooseSong(e.target.value));
  $("song-file").addEventListener("change", (e) => e.target.files[0] && upload(e.target.files[0]));
  $("generate").addEventListener("click", generate);
  $("save-scenario").addEventListener("click", saveScenario);
  $("load-scenario").addEventListener("click", loadScenario);
  $("play").addEventListener("click", play);
  $("pause").addEventListener("click", pause);
  $("seek").addEventListener("input", (e) => seek(e.target.value / 1000));
  $("mute").addEventListener("change", (e) => { $("audio").muted = e.target.checked; });
  $("perform").addEventListener("click", perform);
  $("stop").addEventListener("click", stopShow);
  status("ready");
  document.body.dataset.ready = "1";
  requestAnimationFrame(frame);
}
init().catch((e) => status(e.message, true));
