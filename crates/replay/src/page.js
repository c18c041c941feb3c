// The replay page's player (docs/replay.md): draws one trace at a time with three.js,
// the robot's links posed per frame from the URDF geometry in the trace, feet coloured
// by contact, the support polygon and the projected centre of mass on the ground, the
// light and the goal disc; a timeline with the command, step number and fall markers.
//
// For tests and scripts it exposes `window.gaitlabReplay` ({ready, frames,
// currentFrame, trial, loadMs, errors}) and mirrors it on <body> as data-ready,
// data-frame, data-frames, data-last ("1" at the last frame), data-load-ms and
// data-error, so `chromium --dump-dom` can read it. URL options: `?autoplay=fast`
// (play the whole trial in about 90 moves of the timeline and stop at its end), `?autoplay=1`
// (play at 1×), `#frame=N` or `#frame=last`, `#trial=K` (from 1).
(function () {
  'use strict';
  const body = document.body;
  const state = (window.gaitlabReplay = {
    ready: false, frames: 0, currentFrame: 0, trial: 0, loadMs: null, errors: [],
  });
  function fail(message) {
    state.errors.push(String(message));
    body.dataset.error = state.errors.join('; ');
    const e = document.getElementById('error');
    if (e) e.textContent = state.errors.join('; ');
  }
  window.addEventListener('error', (ev) => fail(ev.message || 'script error'));
  // three.js reports shader and WebGL failures with console.error: count them as errors.
  const consoleError = console.error.bind(console);
  console.error = (...args) => { fail(args.join(' ')); consoleError(...args); };

  const traces = Array.from(document.querySelectorAll('script.gaitlab-trace')).map((s) => ({
    label: s.dataset.label, data: JSON.parse(s.textContent),
  }));
  if (!traces.length) { fail('no trace in the page'); return; }
  if (typeof THREE === 'undefined') { fail('three.js did not load'); return; }

  const query = new URLSearchParams(location.search);
  const hash = new URLSearchParams(location.hash.slice(1));

  // ---- the scene: z up, as in the URDF and the simulation ----
  const view = document.getElementById('view');
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail('WebGL is not available: ' + e.message);
    return;
  }
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xe9eef2);
  const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 100);
  camera.up.set(0, 0, 1);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8899aa, 0.75));
  const sun = new THREE.DirectionalLight(0xffffff, 0.55);
  sun.position.set(-2, -3, 5);
  scene.add(sun);

  // Ground: a plane and a 10 cm grid on z = 0 (GridHelper lies in x-z: turned up).
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(40, 40),
    // Pushed back in depth so that the grid lines on it win even with a 16-bit depth
    // buffer (software WebGL).
    new THREE.MeshBasicMaterial({ color: 0xcfcabd, polygonOffset: true, polygonOffsetFactor: 4, polygonOffsetUnits: 4 }));
  ground.position.z = -0.003;
  scene.add(ground);
  // 10 cm cells, metre lines darker, drawn straight in the x-y plane, each line cut
  // into 0.5 m pieces: software WebGL (SwiftShader) drops a whole line that has an end
  // behind the camera instead of clipping it.
  function gridLines(half, step, color, z) {
    const pts = [];
    const n = Math.round((2 * half) / step);
    for (let i = 0; i <= n; i++) {
      const v = -half + i * step;
      for (let u = -half; u < half - 1e-9; u += 0.5) {
        pts.push(u, v, z, u + 0.5, v, z, v, u, z, v, u + 0.5, z);
      }
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
    return new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color }));
  }
  scene.add(gridLines(10, 0.1, 0xb3ad9d, 0.0));
  scene.add(gridLines(10, 1, 0x857e6c, 0.0002));

  const world = new THREE.Group(); // what belongs to one trace
  scene.add(world);

  const mat = {
    body: new THREE.MeshLambertMaterial({ color: 0x2f6fb0 }),
    leg: new THREE.MeshLambertMaterial({ color: 0xe08a2c }),
    down: new THREE.MeshLambertMaterial({ color: 0x2e9d4a }),
    up: new THREE.MeshLambertMaterial({ color: 0x9a9a9a }),
  };

  function shapeMesh(s, material) {
    let g;
    if (s.type === 'box') g = new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]);
    else if (s.type === 'cylinder') g = new THREE.CylinderGeometry(s.radius, s.radius, s.length, 20);
    else if (s.type === 'capsule') g = new THREE.CapsuleGeometry(s.radius, s.length, 6, 16);
    else if (s.type === 'sphere') g = new THREE.SphereGeometry(s.radius, 16, 12);
    else return null;
    const m = new THREE.Mesh(g, material);
    // three.js builds cylinders and capsules along y, URDF along z.
    if (s.type === 'cylinder' || s.type === 'capsule') m.rotation.x = Math.PI / 2;
    const holder = new THREE.Group();
    holder.position.set(s.origin[0], s.origin[1], s.origin[2]);
    holder.quaternion.set(s.origin[3], s.origin[4], s.origin[5], s.origin[6]);
    holder.add(m);
    return { holder, mesh: m };
  }

  let T = null; // the trace shown: data and its scene objects
  function load(index) {
    const trace = traces[index].data;
    while (world.children.length) world.remove(world.children[0]);
    const footLeg = new Map();
    (trace.feet || []).forEach((link, leg) => footLeg.set(link, leg));
    const links = [];
    const feet = [];
    trace.links.forEach((link, i) => {
      const group = new THREE.Group();
      link.shapes.forEach((s) => {
        const isFoot = footLeg.has(i) && s.type === 'sphere';
        const made = shapeMesh(s, isFoot ? mat.up : i === 0 ? mat.body : mat.leg);
        if (!made) return;
        group.add(made.holder);
        if (isFoot) feet.push({ leg: footLeg.get(i), mesh: made.mesh });
      });
      world.add(group);
      links.push(group);
    });
    // The light: a lamp above its ground point; the goal: a disc around it.
    const lx = trace.light[0], ly = trace.light[1];
    const lamp = new THREE.Mesh(new THREE.SphereGeometry(0.04, 20, 14),
      new THREE.MeshBasicMaterial({ color: 0xf2c230 }));
    lamp.position.set(lx, ly, 0.35);
    world.add(lamp);
    const post = new THREE.Mesh(new THREE.CylinderGeometry(0.006, 0.006, 0.35, 8),
      new THREE.MeshLambertMaterial({ color: 0x8a7a40 }));
    post.rotation.x = Math.PI / 2;
    post.position.set(lx, ly, 0.175);
    world.add(post);
    const goal = new THREE.Mesh(new THREE.CircleGeometry(trace.goal.radius, 64),
      new THREE.MeshBasicMaterial({ color: 0xf2c230, transparent: true, opacity: 0.35, depthWrite: false }));
    goal.position.set(trace.goal.centre[0], trace.goal.centre[1], 0.001);
    world.add(goal);
    // The support polygon (at most one corner per leg: a fan of triangles) and its rim.
    const n = Math.max(3, (trace.legs || []).length || 8);
    const polyGeom = new THREE.BufferGeometry();
    polyGeom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * 3 * n), 3));
    const polyMat = new THREE.MeshBasicMaterial({ color: 0x2e9d4a, transparent: true, opacity: 0.35, side: THREE.DoubleSide, depthWrite: false });
    const poly = new THREE.Mesh(polyGeom, polyMat);
    world.add(poly);
    const rimGeom = new THREE.BufferGeometry();
    rimGeom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3 * (n + 1)), 3));
    const rim = new THREE.Line(rimGeom, new THREE.LineBasicMaterial({ color: 0x1d6b31 }));
    world.add(rim);
    const com = new THREE.Mesh(new THREE.CircleGeometry(0.012, 24), new THREE.MeshBasicMaterial({ color: 0xe0413a }));
    world.add(com);
    // The path of the centre of mass so far.
    const pathGeom = new THREE.BufferGeometry();
    const pathPos = new Float32Array(3 * trace.frames.length);
    trace.frames.forEach((f, k) => { pathPos[3 * k] = f.com[0]; pathPos[3 * k + 1] = f.com[1]; pathPos[3 * k + 2] = 0.0015; });
    pathGeom.setAttribute('position', new THREE.BufferAttribute(pathPos, 3));
    const path = new THREE.Line(pathGeom, new THREE.LineBasicMaterial({ color: 0x6a5acd }));
    world.add(path);

    // Fall markers: the first frame of every command that ended in a fall.
    const firstFrame = new Map();
    trace.frames.forEach((f, k) => { if (f.cmd !== null && !firstFrame.has(f.cmd)) firstFrame.set(f.cmd, k); });
    const marks = document.getElementById('marks');
    marks.innerHTML = '';
    const last = Math.max(1, trace.frames.length - 1);
    let falls = 0;
    trace.commands.forEach((c) => {
      if (c.stable) return;
      falls++;
      const k = firstFrame.get(c.index);
      if (k === undefined) return;
      const i = document.createElement('i');
      i.style.left = (100 * k / last) + '%';
      i.title = 'step ' + c.step + ': ' + c.command + (c.fell ? ' (tipped over)' : ' (unstable)');
      marks.appendChild(i);
    });
    T = { trace, links, feet, poly, polyGeom, polyMat, rim, rimGeom, com, path, falls, n };
    state.frames = trace.frames.length;
    state.trial = index + 1;
    body.dataset.frames = String(trace.frames.length);
    body.dataset.trial = String(index + 1);
    body.dataset.falls = String(falls);
    scrub.max = String(trace.frames.length - 1);
    // Start the camera behind and above the robot's first position.
    const f0 = trace.frames[0].links[0];
    controls.target.set(f0[0], f0[1], 0.08);
    camera.position.set(f0[0] - 0.75, f0[1] - 0.95, 0.65);
    controls.update();
    playT = trace.frames[0].t;
    show(0);
  }

  const scrub = document.getElementById('scrub');
  const hud = document.getElementById('hud');
  const status = document.getElementById('status');
  let current = 0;

  function show(k) {
    const tr = T.trace;
    k = Math.max(0, Math.min(tr.frames.length - 1, k | 0));
    const f = tr.frames[k];
    const before = T.links[0].position.clone();
    f.links.forEach((p, i) => {
      const g = T.links[i];
      g.position.set(p[0], p[1], p[2]);
      g.quaternion.set(p[3], p[4], p[5], p[6]);
    });
    T.feet.forEach((ft) => { ft.mesh.material = f.contacts[ft.leg] === '1' ? mat.down : mat.up; });
    // Support polygon: fan from the first corner; its rim closed.
    const s = f.support;
    const pos = T.polyGeom.attributes.position.array;
    let tri = 0;
    for (let i = 1; i + 1 < s.length && tri < T.n; i++, tri++) {
      const c = [s[0], s[i], s[i + 1]];
      for (let j = 0; j < 3; j++) { pos[9 * tri + 3 * j] = c[j][0]; pos[9 * tri + 3 * j + 1] = c[j][1]; pos[9 * tri + 3 * j + 2] = 0.001; }
    }
    T.polyGeom.setDrawRange(0, 3 * tri);
    T.polyGeom.attributes.position.needsUpdate = true;
    const rp = T.rimGeom.attributes.position.array;
    const rn = Math.min(s.length, T.n);
    for (let i = 0; i <= rn && rn > 0; i++) { const c = s[i % rn]; rp[3 * i] = c[0]; rp[3 * i + 1] = c[1]; rp[3 * i + 2] = 0.0012; }
    T.rimGeom.setDrawRange(0, rn > 1 ? rn + 1 : 0);
    T.rimGeom.attributes.position.needsUpdate = true;
    T.com.position.set(f.com[0], f.com[1], 0.0018);
    const inside = s.length >= 3 && s.every((a, i) => {
      const b = s[(i + 1) % s.length];
      return (b[0] - a[0]) * (f.com[1] - a[1]) - (b[1] - a[1]) * (f.com[0] - a[0]) > 0;
    });
    T.polyMat.color.setHex(inside ? 0x2e9d4a : 0xd33a2c);
    T.path.geometry.setDrawRange(0, k + 1);
    if (document.getElementById('follow').checked) {
      const d = T.links[0].position.clone().sub(before);
      d.z = 0;
      controls.target.add(d);
      camera.position.add(d);
    }
    const c = f.cmd === null ? null : tr.commands[f.cmd];
    const down = (f.contacts.match(/1/g) || []).length;
    hud.textContent =
      (traces[state.trial - 1].label + '   seed ' + tr.seed + '   ' + tr.mode + (tr.passed ? '   passed' : '   failed')) + '\n' +
      (c ? 'step ' + c.step + ' / ' + tr.commands.length + '   command ' + c.command +
        (c.stable ? '' : c.fell ? '   FALL (tipped over)' : '   FALL (unstable)') : 'settling after the reset') + '\n' +
      't = ' + f.t.toFixed(3) + ' s   physics step ' + f.step + '   feet down ' + down + '  ' + f.contacts;
    current = k;
    scrub.value = String(k);
    state.currentFrame = k;
    body.dataset.frame = String(k);
    body.dataset.last = k === tr.frames.length - 1 ? '1' : '0';
    status.textContent = 'frame ' + (k + 1) + ' / ' + tr.frames.length + (T.falls ? '   ' + T.falls + ' falls' : '   no falls');
  }

  // ---- playback ----
  let playing = false;
  let speed = 1;
  let playT = 0;
  let lastWall = null;
  const playButton = document.getElementById('play');
  function setPlaying(on) {
    playing = on;
    playButton.textContent = on ? 'Pause' : 'Play';
    lastWall = null;
    if (on && current >= T.trace.frames.length - 1) { playT = T.trace.frames[0].t; show(0); }
    if (on) playT = T.trace.frames[current].t;
  }
  playButton.addEventListener('click', () => { fastStep = 0; setPlaying(!playing); });
  const speedSelect = document.getElementById('speed');
  speedSelect.addEventListener('change', () => { speed = Number(speedSelect.value); });
  scrub.addEventListener('input', () => { show(Number(scrub.value)); playT = T.trace.frames[current].t; });
  const trialSelect = document.getElementById('trial');
  traces.forEach((t, i) => {
    const o = document.createElement('option');
    o.value = String(i);
    o.textContent = t.label + (t.data.passed ? ' (passed)' : ' (failed)');
    trialSelect.appendChild(o);
  });
  trialSelect.addEventListener('change', () => { fastStep = 0; setPlaying(false); load(Number(trialSelect.value)); });
  window.addEventListener('keydown', (e) => {
    if (e.target && e.target.tagName === 'SELECT') return;
    if (e.key === ' ') { setPlaying(!playing); e.preventDefault(); }
    if (e.key === 'ArrowRight') show(current + 1);
    if (e.key === 'ArrowLeft') show(current - 1);
  });

  // `?autoplay=fast` moves a fixed number of frames every 10 ms of timer time (about 90
  // moves to the end), not per animation frame: a headless browser's virtual time runs
  // timers at once but draws animation frames rarely.
  let fastStep = 0;
  function fastTick() {
    if (!playing || fastStep === 0) return;
    const k = Math.min(T.trace.frames.length - 1, current + fastStep);
    show(k);
    renderer.render(scene, camera);
    if (k >= T.trace.frames.length - 1) setPlaying(false);
    else setTimeout(fastTick, 10);
  }
  function advance(now) {
    if (!playing || fastStep > 0) return;
    if (lastWall === null) { lastWall = now; return; }
    const frames = T.trace.frames;
    playT += ((now - lastWall) / 1000) * speed;
    lastWall = now;
    let k = current;
    while (k + 1 < frames.length && frames[k + 1].t <= playT) k++;
    if (k !== current) show(k);
    if (k >= frames.length - 1) setPlaying(false);
  }

  function resize() {
    const w = view.clientWidth, h = view.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
  }
  window.addEventListener('resize', resize);

  function frame(now) {
    advance(now);
    renderer.render(scene, camera);
    requestAnimationFrame(frame);
  }

  // ---- start ----
  const trialWanted = Math.max(1, Math.min(traces.length, Number(hash.get('trial')) || 1));
  trialSelect.value = String(trialWanted - 1);
  resize();
  load(trialWanted - 1);
  const want = hash.get('frame');
  if (want === 'last') show(T.trace.frames.length - 1);
  else if (want !== null && want !== '') show(Number(want));
  const autoplay = query.get('autoplay');
  if (autoplay === 'fast') {
    fastStep = Math.max(1, Math.ceil(T.trace.frames.length / 90));
    setPlaying(true);
    setTimeout(fastTick, 10);
  } else if (autoplay) {
    setPlaying(true);
  }
  // The first picture is drawn at once, not only at the next animation frame: a
  // headless screenshot may be taken before one comes.
  renderer.render(scene, camera);
  state.ready = true;
  // Milliseconds from the start of navigation to the first picture drawn.
  state.loadMs = Math.round(performance.now());
  body.dataset.loadMs = String(state.loadMs);
  body.dataset.ready = '1';
  requestAnimationFrame(frame);
})();
