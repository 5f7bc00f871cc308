// softshape viewer (docs/visualisation.md): plays back the frames that softshape computed from a
// run log through the model's kinematics. The page does no kinematics: it draws the embedded
// points (integer micrometres) and series as they are.
(function () {
  "use strict";

  const TIP_COLOUR = 0xff00ff; // the tip marker: unlit, drawn over everything (tests find it)
  const SEGMENT_COLOURS = [0x3d7fd9, 0x2fa37a, 0x8a6ad1, 0xc9822f];
  const TENDON_COLOURS = [0xe08a00, 0x1f9e3a, 0x2060c0, 0x9c5b2e, 0xd04040, 0x008c8c];
  const GHOST_COLOUR = 0x7fd0ff;

  const scene = JSON.parse(document.getElementById("scene").textContent);
  // "frames_encoding": "delta": every frame after the first holds differences from the previous
  // frame (integers); undo that once here.
  function accumulate(frames) {
    const add = (cur, prev) => {
      for (let i = 0; i < cur.length; ++i) {
        if (Array.isArray(cur[i])) add(cur[i], prev[i]);
        else cur[i] += prev[i];
      }
    };
    for (let f = 1; f < frames.length; ++f) add(frames[f], frames[f - 1]);
  }
  if (scene.frames_encoding === "delta")
    for (const c of scene.cases) for (const key of ["backbone", "tendons", "normals"]) if (c[key]) accumulate(c[key]);
  const S = scene.scale; // metres per stored unit
  const robot = scene.robot;
  const nseg = robot.segments.length;
  const pps = scene.points_per_segment;

  // ---- URL options: ?a=b&c=d or #a=b&c=d (the hash wins) --------------------------------------
  function readOptions() {
    const o = {};
    const add = (text) => {
      for (const part of text.replace(/^[?#]/, "").split("&")) {
        if (!part) continue;
        const eq = part.indexOf("=");
        const key = decodeURIComponent(eq < 0 ? part : part.slice(0, eq));
        o[key] = eq < 0 ? "1" : decodeURIComponent(part.slice(eq + 1));
      }
    };
    add(window.location.search);
    add(window.location.hash);
    return o;
  }
  function parseVec3(text) {
    const v = String(text).split(",").map(Number);
    return v.length === 3 && v.every(Number.isFinite) ? v : null;
  }

  // ---- renderer, cameras, controls ----------------------------------------------------------
  const host = document.getElementById("view");
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0xffffff, 1);
  host.appendChild(renderer.domElement);
  const world = new THREE.Scene();
  world.add(new THREE.AmbientLight(0xffffff, 0.55));
  const sun = new THREE.DirectionalLight(0xffffff, 0.6);
  sun.position.set(1, -2, 3);
  world.add(sun);

  const perspective = new THREE.PerspectiveCamera(40, 1, 1e-3, 100);
  const orthographic = new THREE.OrthographicCamera(-1, 1, 1, -1, -100, 100);
  for (const c of [perspective, orthographic]) c.up.set(0, 0, 1);
  let camera = perspective;
  let controls = null;
  let centre = new THREE.Vector3().fromArray(scene.view.center);
  let span = scene.view.span; // [m] height of the orthographic view

  const VIEWS = {
    // direction from the centre to the camera, and the screen's up
    front: { dir: [0, -1, 0], up: [0, 0, 1] }, // right = +x, up = +z
    side: { dir: [1, 0, 0], up: [0, 0, 1] }, // right = +y, up = +z
    top: { dir: [0, 0, 1], up: [0, 1, 0] }, // right = +x, up = +y
    iso: { dir: [1, -1.3, 0.8], up: [0, 0, 1] },
  };

  function size() {
    return [Math.max(1, host.clientWidth), Math.max(1, host.clientHeight)];
  }
  function fitCameras() {
    const [w, h] = size();
    const aspect = w / h;
    renderer.setSize(w, h, true);
    perspective.aspect = aspect;
    perspective.updateProjectionMatrix();
    orthographic.left = (-span / 2) * aspect;
    orthographic.right = (span / 2) * aspect;
    orthographic.top = span / 2;
    orthographic.bottom = -span / 2;
    orthographic.updateProjectionMatrix();
  }
  function setView(name, ortho) {
    const v = VIEWS[name] || VIEWS.iso;
    camera = ortho ? orthographic : perspective;
    const dir = new THREE.Vector3().fromArray(v.dir).normalize();
    const distance = ortho ? 10 * span : (0.5 * span) / Math.tan((20 * Math.PI) / 180) * 1.15;
    camera.up.fromArray(v.up);
    camera.position.copy(centre).addScaledVector(dir, distance);
    camera.zoom = 1;
    orthographic.near = 0;
    orthographic.far = 20 * span;
    perspective.near = distance / 100;
    perspective.far = distance * 10;
    fitCameras();
    camera.lookAt(centre);
    if (controls) controls.dispose();
    controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.target.copy(centre);
    controls.screenSpacePanning = true;
    controls.update();
    document.getElementById("ortho").checked = ortho;
    for (const axis of ["x", "y", "z"])
      for (const sprite of tickLabels[axis]) sprite.visible = HIDDEN_TICKS[name] !== axis;
  }

  // ---- static scene: grid, axes, labels in metres, base platform ------------------------------
  function niceStep(x) {
    const p = Math.pow(10, Math.floor(Math.log10(x)));
    for (const m of [1, 2, 5, 10]) if (m * p >= x) return m * p;
    return 10 * p;
  }
  function label(text, position, height) {
    const canvas = document.createElement("canvas");
    const ctx = canvas.getContext("2d");
    ctx.font = "32px sans-serif";
    canvas.width = Math.ceil(ctx.measureText(text).width) + 8;
    canvas.height = 40;
    ctx.font = "32px sans-serif";
    ctx.fillStyle = "#333";
    ctx.textBaseline = "middle";
    ctx.fillText(text, 4, 20);
    const texture = new THREE.CanvasTexture(canvas);
    texture.minFilter = THREE.LinearFilter; // no mipmaps: any canvas size, no resize
    texture.generateMipmaps = false;
    const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: texture, depthTest: false }));
    sprite.scale.set((height * canvas.width) / canvas.height, height, 1);
    sprite.position.fromArray(position);
    world.add(sprite);
    return sprite;
  }
  function metres(v, step) {
    const digits = Math.max(0, Math.ceil(-Math.log10(step) - 1e-9));
    return v.toFixed(digits) + " m";
  }
  const tickLabels = { x: [], y: [], z: [] };
  const HIDDEN_TICKS = { front: "y", side: "x", top: "z" }; // the axis the camera looks along
  (function buildStatic() {
    const step = niceStep(span / 8);
    const half = Math.ceil((0.75 * span) / step) * step;
    const cx = Math.round(centre.x / step) * step;
    const cy = Math.round(centre.y / step) * step;
    const grid = new THREE.GridHelper(2 * half, Math.round((2 * half) / step), 0x999999, 0xdddddd);
    grid.rotation.x = Math.PI / 2; // GridHelper lies in x-z; the world's ground is z = 0
    grid.position.set(cx, cy, 0);
    world.add(grid);
    const axisLength = step;
    world.add(new THREE.AxesHelper(axisLength));
    const h = span / 28;
    label("x", [axisLength + 0.6 * h, 0, 0], h);
    label("y", [0, axisLength + 0.6 * h, 0], h);
    label("z", [0, 0, axisLength + 0.8 * h], h);
    // tick labels in metres along the x and y axes (every other grid line) and up the z axis;
    // a view along an axis hides that axis's labels (they would fall on one point)
    const n = Math.round(half / step);
    for (let k = -n; k <= n; k += 2) {
      if (k === 0) continue;
      tickLabels.x.push(label("x " + metres(k * step, step), [k * step, -0.9 * h, 0], h * 0.7));
      tickLabels.y.push(label("y " + metres(k * step, step), [-2.4 * h, k * step, 0], h * 0.7));
    }
    const top = scene.bounds ? scene.bounds.max[2] : span;
    for (let k = 1; k * step <= top + 1e-9; ++k)
      tickLabels.z.push(label("z " + metres(k * step, step), [-2.4 * h, 0, k * step], h * 0.7));
    label(metres(0, step), [-1.5 * h, -0.9 * h, 0], h * 0.7);
    // base platform
    const base = robot.base;
    const r0 = robot.segments[0].radius_m;
    const plate = new THREE.Mesh(
      new THREE.CylinderGeometry(r0 * 1.3, r0 * 1.3, Math.max(r0 * 0.12, 1e-3), 32),
      new THREE.MeshLambertMaterial({ color: 0x888888 })
    );
    plate.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), new THREE.Vector3().fromArray(base.normal));
    plate.position.fromArray(base.position);
    world.add(plate);
  })();

  // ---- the robot: tubes, centre line, platforms, tendons, tip, ghost -------------------------
  const tubes = [];
  const ghostTubes = [];
  const platforms = [];
  for (let i = 0; i < nseg; ++i) {
    const r = robot.segments[i].radius_m;
    tubes.push(
      new THREE.Mesh(
        new THREE.BufferGeometry(),
        new THREE.MeshLambertMaterial({ color: SEGMENT_COLOURS[i % SEGMENT_COLOURS.length], transparent: true, opacity: 0.45, depthWrite: false })
      )
    );
    ghostTubes.push(
      new THREE.Mesh(
        new THREE.BufferGeometry(),
        new THREE.MeshBasicMaterial({ color: GHOST_COLOUR, transparent: true, opacity: 0.22, depthWrite: false })
      )
    );
    const plate = new THREE.Mesh(
      new THREE.CylinderGeometry(r * 1.1, r * 1.1, Math.max(r * 0.1, 1e-3), 32),
      new THREE.MeshLambertMaterial({ color: 0x6b6b6b })
    );
    platforms.push(plate);
    world.add(tubes[i], ghostTubes[i], plate);
  }
  function lineOf(colour, width) {
    const geometry = new THREE.BufferGeometry();
    const line = new THREE.Line(geometry, new THREE.LineBasicMaterial({ color: colour, linewidth: width }));
    world.add(line);
    return line;
  }
  const centreLine = lineOf(0x20324a, 2);
  centreLine.renderOrder = 10; // over the z axis where the robot stands straight on it
  const ghostLine = lineOf(GHOST_COLOUR, 1);
  const tendonLines = robot.tendons.map((t, j) => lineOf(TENDON_COLOURS[j % TENDON_COLOURS.length], 2));
  const minRadius = Math.min.apply(null, robot.segments.map((s) => s.radius_m));
  const tip = new THREE.Mesh(
    new THREE.SphereGeometry(Math.max(0.45 * minRadius, span / 120), 24, 16),
    // transparent (opacity 1) so it is drawn after the translucent tubes and ghost: renderOrder
    // then puts it last, over everything, in its exact colour
    new THREE.MeshBasicMaterial({ color: TIP_COLOUR, depthTest: false, transparent: true, opacity: 1 })
  );
  tip.renderOrder = 1000;
  world.add(tip);

  function setLine(line, ints, from, count) {
    const a = new Float32Array(count * 3);
    for (let k = 0; k < count * 3; ++k) a[k] = ints[from * 3 + k] * S;
    line.geometry.dispose();
    line.geometry = new THREE.BufferGeometry();
    line.geometry.setAttribute("position", new THREE.BufferAttribute(a, 3));
  }
  function point(ints, k) {
    return new THREE.Vector3(ints[3 * k] * S, ints[3 * k + 1] * S, ints[3 * k + 2] * S);
  }
  function setTubes(meshes, ints) {
    for (let i = 0; i < nseg; ++i) {
      const pts = [];
      for (let k = i * pps; k <= (i + 1) * pps; ++k) pts.push(point(ints, k));
      const curve = new THREE.CatmullRomCurve3(pts);
      meshes[i].geometry.dispose();
      meshes[i].geometry = new THREE.TubeGeometry(curve, 4 * pps, robot.segments[i].radius_m, 16, false);
    }
  }

  // ---- state ---------------------------------------------------------------------------------
  const cases = scene.cases;
  let current = 0; // case index
  let frame = 0;
  let time = 0; // [s]
  let playing = false;
  let speed = 1;
  let lastTick = null;
  let readyPending = true;
  const show = { tubes: true, platforms: true }; // URL tubes=0, platforms=0

  function drawable(c) {
    return Boolean(c && c.t && c.t.length > 0); // three.js hides only on visible === false
  }
  function frameAt(c, t) {
    // the frame nearest to t
    const ts = c.t;
    let lo = 0;
    let hi = ts.length - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid;
      else hi = mid;
    }
    return Math.abs(ts[hi] - t) < Math.abs(ts[lo] - t) ? hi : lo;
  }
  function statusText(c) {
    if (c.status === "ok") return "";
    const end = c.log_end_s != null ? ` at ${c.log_end_s.toFixed(3)} s` : "";
    return `${c.status}${end}`;
  }

  function showFrame() {
    const c = cases[current];
    const overlay = document.getElementById("overlay");
    const visible = drawable(c);
    for (const o of [centreLine, ghostLine, tip].concat(tubes, ghostTubes, platforms, tendonLines)) o.visible = visible;
    if (!visible) {
      overlay.textContent = `${c.name}: no log drawn (${c.status}${c.message ? ": " + c.message : ""})`;
      return;
    }
    const f = frame;
    const bb = c.backbone[f];
    const npts = bb.length / 3;
    setLine(centreLine, bb, 0, npts);
    setTubes(tubes, bb);
    tip.position.copy(point(bb, npts - 1));
    for (let i = 0; i < nseg; ++i) {
      platforms[i].position.copy(point(bb, (i + 1) * pps));
      const n = c.normals[f];
      platforms[i].quaternion.setFromUnitVectors(
        new THREE.Vector3(0, 1, 0),
        new THREE.Vector3(n[3 * i], n[3 * i + 1], n[3 * i + 2]).normalize()
      );
    }
    for (const m of tubes) m.visible = show.tubes;
    for (const m of platforms) m.visible = show.platforms;
    const showTendons = document.getElementById("show-tendons").checked;
    c.tendons[f].forEach((ints, j) => {
      setLine(tendonLines[j], ints, 0, ints.length / 3);
      tendonLines[j].visible = showTendons;
    });
    const ghostOn = document.getElementById("ghost").checked && c.ref_index && c.ref_index[f] >= 0;
    ghostLine.visible = ghostOn;
    for (const g of ghostTubes) g.visible = ghostOn && show.tubes;
    if (ghostOn) {
      const shape = c.ref_shapes[c.ref_index[f]];
      setLine(ghostLine, shape, 0, shape.length / 3);
      setTubes(ghostTubes, shape);
    }
    const t = c.t[f];
    const tipM = point(bb, npts - 1);
    overlay.textContent =
      `t = ${t.toFixed(3)} s   tip = (${tipM.x.toFixed(4)}, ${tipM.y.toFixed(4)}, ${tipM.z.toFixed(4)}) m` +
      (c.status !== "ok" ? `\n${c.name}: ${statusText(c)}${c.message ? " — " + c.message : ""}` : "");
    document.getElementById("time-label").textContent = `t = ${t.toFixed(3)} s`;
    document.getElementById("time").value = String(f);
    drawSeries();
  }

  // ---- time series: q (solid) and reference (dashed) per coordinate, cursor at the current time
  const seriesCanvas = document.getElementById("series");
  function drawSeries() {
    const c = cases[current];
    const dpr = window.devicePixelRatio || 1;
    const w = seriesCanvas.clientWidth;
    const h = seriesCanvas.clientHeight;
    seriesCanvas.width = Math.round(w * dpr);
    seriesCanvas.height = Math.round(h * dpr);
    const ctx = seriesCanvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    if (!drawable(c)) return;
    const coords = robot.coordinates;
    const rows = coords.length;
    const top = 8;
    const bottom = 28;
    const left = 58;
    const right = 10;
    const ph = (h - top - bottom) / rows;
    const ts = c.t;
    const t0 = ts[0];
    const t1 = Math.max(ts[ts.length - 1], t0 + 1e-9);
    const X = (t) => left + ((t - t0) / (t1 - t0)) * (w - left - right);
    ctx.font = "11px sans-serif";
    for (let k = 0; k < rows; ++k) {
      const y0 = top + k * ph;
      const qs = c.q[k];
      const rs = c.ref ? c.ref[k] : [];
      let lo = Infinity;
      let hi = -Infinity;
      for (const v of qs.concat(rs)) {
        if (v === null) continue;
        lo = Math.min(lo, v);
        hi = Math.max(hi, v);
      }
      if (!(hi > lo)) {
        lo -= 1e-3;
        hi += 1e-3;
      }
      const pad = 0.08 * (hi - lo);
      lo -= pad;
      hi += pad;
      const Y = (v) => y0 + ph - 4 - ((v - lo) / (hi - lo)) * (ph - 10);
      ctx.strokeStyle = "#ccc";
      ctx.setLineDash([]);
      ctx.strokeRect(left, y0 + 2, w - left - right, ph - 6);
      ctx.fillStyle = "#333";
      ctx.fillText(`${coords[k].name} (${coords[k].unit})`, 4, y0 + 14);
      ctx.fillStyle = "#777";
      ctx.fillText(hi.toPrecision(3), 4, y0 + 28);
      ctx.fillText(lo.toPrecision(3), 4, y0 + ph - 6);
      const plot = (values, colour, dash) => {
        ctx.strokeStyle = colour;
        ctx.setLineDash(dash);
        ctx.beginPath();
        let pen = false;
        values.forEach((v, i) => {
          if (v === null) {
            pen = false;
            return;
          }
          if (pen) ctx.lineTo(X(ts[i]), Y(v));
          else ctx.moveTo(X(ts[i]), Y(v));
          pen = true;
        });
        ctx.stroke();
      };
      if (rs.length) plot(rs, "#444", [5, 4]);
      plot(qs, "#3d7fd9", []);
    }
    ctx.setLineDash([]);
    ctx.fillStyle = "#333";
    ctx.fillText(`t (s): ${t0.toFixed(2)} … ${t1.toFixed(2)}    q solid, reference dashed`, left, h - 10);
    const x = X(ts[frame]);
    ctx.strokeStyle = "#d0021b";
    ctx.beginPath();
    ctx.moveTo(x, top);
    ctx.lineTo(x, h - bottom + 4);
    ctx.stroke();
  }

  // ---- case list, controls ------------------------------------------------------------------
  const list = document.getElementById("case-list");
  cases.forEach((c, i) => {
    const li = document.createElement("li");
    li.textContent = c.name;
    li.dataset.index = String(i);
    if (c.status !== "ok") li.classList.add("failed");
    if (!drawable(c)) li.classList.add("nolog");
    const note = statusText(c) || (drawable(c) ? "" : "no log");
    if (note) {
      const span = document.createElement("span");
      span.className = "note";
      span.textContent = note;
      li.appendChild(span);
    }
    if (c.message) li.title = c.message;
    li.addEventListener("click", () => selectCase(i, time));
    list.appendChild(li);
  });
  if (cases.length < 2) document.getElementById("cases").style.display = "none";
  if (cases.length < 2) document.querySelector("main").style.gridTemplateColumns = "0 1fr 380px";

  function selectCase(i, t) {
    current = Math.min(Math.max(0, i | 0), cases.length - 1);
    for (const li of list.children) {
      const on = Number(li.dataset.index) === current;
      li.classList.toggle("current", on);
      if (on) li.scrollIntoView({ block: "nearest" });
    }
    const c = cases[current];
    const slider = document.getElementById("time");
    slider.max = String(drawable(c) ? c.t.length - 1 : 0);
    time = drawable(c) ? Math.min(Math.max(t, c.t[0]), c.t[c.t.length - 1]) : 0;
    frame = drawable(c) ? frameAt(c, time) : 0;
    const status = document.getElementById("case-status");
    status.textContent = `${c.name}${c.status !== "ok" ? " — " + statusText(c) : ""}`;
    status.classList.toggle("failed", c.status !== "ok");
    showFrame();
    markPending();
  }
  function setPlaying(on) {
    playing = on;
    lastTick = null;
    document.getElementById("play").textContent = on ? "❚❚" : "▶";
  }
  document.getElementById("play").addEventListener("click", () => setPlaying(!playing));
  document.getElementById("time").addEventListener("input", (e) => {
    const c = cases[current];
    if (!drawable(c)) return;
    setPlaying(false);
    frame = Number(e.target.value);
    time = c.t[frame];
    showFrame();
  });
  document.getElementById("speed").addEventListener("change", (e) => {
    speed = Number(e.target.value) || 1;
  });
  for (const b of document.querySelectorAll("[data-view]"))
    b.addEventListener("click", () => setView(b.dataset.view, document.getElementById("ortho").checked));
  document.getElementById("ortho").addEventListener("change", (e) => setView(currentView, e.target.checked));
  for (const id of ["ghost", "show-tendons"]) document.getElementById(id).addEventListener("change", showFrame);
  document.addEventListener("keydown", (e) => {
    if (e.target.tagName === "INPUT" || e.target.tagName === "SELECT") return;
    if (e.code === "Space") {
      setPlaying(!playing);
      e.preventDefault();
    }
  });

  let currentView = "iso";
  function applyOptions() {
    const o = readOptions();
    const c = parseVec3(o.center || "");
    centre = c ? new THREE.Vector3().fromArray(c) : new THREE.Vector3().fromArray(scene.view.center);
    const s = Number(o.span);
    span = Number.isFinite(s) && s > 0 ? s : scene.view.span;
    currentView = VIEWS[o.view] ? o.view : "iso";
    setView(currentView, o.ortho === "1" || o.ortho === "true");
    const off = (key) => o[key] === "0" || o[key] === "false";
    show.tubes = !off("tubes");
    show.platforms = !off("platforms");
    if (o.ghost !== undefined) document.getElementById("ghost").checked = !off("ghost");
    if (o.tendons !== undefined) document.getElementById("show-tendons").checked = !off("tendons");
    const sp = Number(o.speed);
    if (Number.isFinite(sp) && sp > 0) speed = sp;
    const t = Number(o.t);
    const hasTime = o.t !== undefined && Number.isFinite(t);
    selectCase(Number(o.case) || 0, hasTime ? t : 0);
    setPlaying(o.play === "1" || (!hasTime && o.play !== "0"));
  }

  // ---- the loop: data-ready is set once a frame of the current state has been rendered -------
  function markPending() {
    readyPending = true;
    document.body.removeAttribute("data-ready");
  }
  function loop(now) {
    if (playing && drawable(cases[current])) {
      const c = cases[current];
      if (lastTick !== null) {
        time += ((now - lastTick) / 1000) * speed;
        if (time > c.t[c.t.length - 1]) time = c.t[0];
        const f = frameAt(c, time);
        if (f !== frame) {
          frame = f;
          showFrame();
        }
      }
      lastTick = now;
    }
    if (controls) controls.update();
    renderer.render(world, camera);
    if (readyPending) {
      readyPending = false;
      document.body.dataset.case = String(current);
      document.body.dataset.time = drawable(cases[current]) ? String(cases[current].t[frame]) : "";
      document.body.dataset.ready = "1";
    }
    window.requestAnimationFrame(loop);
  }

  document.getElementById("title").textContent = scene.title;
  document.title = scene.title;
  window.addEventListener("resize", () => {
    fitCameras();
    drawSeries();
  });
  window.addEventListener("hashchange", applyOptions);
  applyOptions();
  window.requestAnimationFrame(loop);
})();
