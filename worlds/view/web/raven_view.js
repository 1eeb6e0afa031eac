// The page of `raven view` (worlds/view/): a run, a compare or a sweep
// folder in 3D, from the data/*.js scripts beside this file. Everything the
// page shows is also in window.raven (the tests read the drawn positions
// back from it): raven.setTime(t), raven.drawn(), raven.play(), ...
(function () {
  'use strict';

  const R = (window.raven = {
    ready: false, timing: {}, kind: null, time: 0, duration: 0, playing: false, problems: [], errors: [],
    runs: [], sweep: null,
  });
  window.addEventListener('error', (e) => R.errors.push(String(e.message || e)));

  const $ = (id) => document.getElementById(id);
  const RUN_COLOURS = ['#4e9af1', '#f39c12', '#2ecc71', '#e84393', '#9b59b6', '#1abc9c', '#e67e22', '#95a5a6'];
  const FAILED = 0xf21410;
  const EVENT_COLOURS = {
    failure: '#ff3b30', down: '#ff9500', crash: '#ff9500', collision: '#ffd60a', left_room: '#bf5af2',
    health: '#64d2ff',
  };
  // Collisions by class (Simulation::collision_class), as the sweep map's
  // regions colours them; a pillar's black would vanish on the dark page, so
  // it is the pillar's own colour here. other-pillar, other-wall and
  // other-floor (two vehicles that are not the failed one) are "other".
  const COLLISION_CLASSES = {
    pillar: ['#dcbd80', 'pillar'], leading: ['#1f77b4', 'leading neighbour'], trailing: ['#d62728', 'trailing neighbour'],
    opposite: ['#2ca02c', 'opposite vehicle'], other: ['#9467bd', 'other (not the failed vehicle)'], wall: ['#8c564b', 'wall'],
    floor: ['#17becf', 'floor'], unknown: ['#ffd60a', 'collision (class not given)'],
  };
  const collisionClass = (e) => {
    const c = e.class || '';
    if (c.startsWith('other')) return 'other';
    return COLLISION_CLASSES[c] ? c : 'unknown';
  };
  const eventColour = (e) => (e.kind === 'collision' ? COLLISION_CLASSES[collisionClass(e)][0] : EVENT_COLOURS[e.kind] || '#dddddd');
  const OUTCOME = {  // the classes of render/plot_sweep.cpp's regions figure
    none: ['#bbbbbb', 'no collision'], pillar: ['#000000', 'pillar'], leading: ['#1f77b4', 'leading'],
    trailing: ['#d62728', 'trailing'], opposite: ['#2ca02c', 'opposite'], other: ['#9467bd', 'other'],
    wall: ['#8c564b', 'wall'], down: ['#7f7f7f', 'failed vehicle down'], error: ['#ff7f0e', 'error (no result)'],
  };

  // ------------------------------------------------------------ problems

  function showProblems(list) {
    if (!list.length) return;
    R.problems = R.problems.concat(list);
    const box = $('problems');
    box.hidden = false;
    box.innerHTML = '';
    const b = document.createElement('b');
    b.textContent = R.problems.length === 1 ? 'This folder cannot be shown in full:' : 'This folder cannot be shown in full (' + R.problems.length + ' problems):';
    box.appendChild(b);
    for (const p of R.problems) {
      const d = document.createElement('div');
      d.textContent = '\u2022 ' + p;
      box.appendChild(d);
    }
  }

  function loadScript(src) {
    return new Promise((resolve, reject) => {
      const s = document.createElement('script');
      s.src = src;
      s.onload = resolve;
      s.onerror = () => reject(new Error(src + ' did not load: the page\'s folder is incomplete; write it again with raven view DIR'));
      document.head.appendChild(s);
    });
  }

  // ------------------------------------------------------------ run data

  // A series of the script ({f32: base64 of little-endian float32}) as a
  // Float32Array over its bytes: nothing parsed number by number.
  function decode(a) {
    if (!a || typeof a.f32 !== 'string') return null;
    const bin = atob(a.f32), n = bin.length, bytes = new Uint8Array(n);
    for (let i = 0; i < n; ++i) bytes[i] = bin.charCodeAt(i);
    return new Float32Array(bytes.buffer, 0, n >> 2);
  }

  // A run's series as typed arrays in SI units.
  function prepareRun(d, entry, k) {
    const n = d.t.length;
    const num = decode;
    const run = {
      k, label: d.label, shift: entry.shift || 0, d, n, t: Float64Array.from(d.t), end: d.end_t,
      colour: RUN_COLOURS[k % RUN_COLOURS.length], events: d.events || [], failure: d.failure_t,
      dmin: num(d.d_min),
      vehicles: d.vehicles.map((v, i) => ({
        name: v.name, i, pos: num(v.pos), att: num(v.att), lambda: num(v.lambda),
        thrust: num(v.thrust), lambda_hat: num(v.lambda_hat), cmd: num(v.cmd),
        down_t: v.down_t, crashed_t: v.crashed_t,
        colour: (d.scene.vehicles[i] || {}).colour || '#4e9af1', geom: d.scene.vehicles[i],
      })),
    };
    return run;
  }

  // Index i and fraction f of local time tl: between rows i and i + 1.
  function locate(run, tl) {
    const t = run.t;
    if (tl <= t[0]) return [0, 0];
    if (tl >= t[run.n - 1]) return [run.n - 1, 0];
    let lo = 0, hi = run.n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (t[mid] <= tl) lo = mid; else hi = mid;
    }
    return [lo, (tl - t[lo]) / (t[hi] - t[lo])];
  }
  function sample(arr, width, i, f, c) {
    const a = arr[i * width + c];
    if (f === 0 || i + 1 >= arr.length / width) return a;
    return a + (arr[(i + 1) * width + c] - a) * f;
  }
  const localTime = (run, tau) => Math.min(Math.max(tau + run.shift, 0), run.end);

  // ------------------------------------------------------------ 3D world

  let renderer, camera, controls, cameraMode = 'free', overlay = false, dirty = true;
  const scenes = [];  // one per run (its room and, side by side, its vehicles)

  function buildRoom(scene, s) {
    const [X, Y, Z] = s.room;
    scene.background = new THREE.Color(0x1a1c21);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 0.9));
    const sun = new THREE.DirectionalLight(0xffffff, 0.6);
    sun.position.set(3, -4, 8);
    scene.add(sun);
    const floor = new THREE.Mesh(new THREE.PlaneBufferGeometry(X, Y), new THREE.MeshLambertMaterial({ color: 0x4d545e }));
    scene.add(floor);
    const grid = new THREE.GridHelper(Math.max(X, Y), Math.round(Math.max(X, Y)), 0x6b7480, 0x6b7480);
    grid.rotation.x = Math.PI / 2;
    grid.position.z = 0.002;
    scene.add(grid);
    if (s.walls) {
      const box = new THREE.BoxBufferGeometry(X, Y, Z);
      const edges = new THREE.LineSegments(new THREE.EdgesGeometry(box), new THREE.LineBasicMaterial({ color: 0x8c939e }));
      edges.position.z = Z / 2;
      scene.add(edges);
    }
    for (const o of s.obstacles) {
      let m;
      if (o.type === 'box') {
        m = new THREE.Mesh(new THREE.BoxBufferGeometry(o.size[0], o.size[1], o.size[2]), new THREE.MeshLambertMaterial({ color: 0xb39e7a }));
        m.position.set(o.position[0], o.position[1], o.position[2]);
      } else {
        m = new THREE.Mesh(new THREE.CylinderBufferGeometry(o.radius, o.radius, o.height, 32), new THREE.MeshLambertMaterial({ color: 0xdcbd80 }));
        m.rotation.x = Math.PI / 2;
        m.position.set(o.position[0], o.position[1], o.position[2] + o.height / 2);
      }
      scene.add(m);
    }
  }

  // A material whose instances each have a colour (instColor) and opacity
  // (instAlpha), as three.js r111's InstancedMesh has only the matrix. A
  // vertex's own colour is kept where its `tint` is 0 (a vehicle's nose and
  // arms), multiplied by the instance's where it is 1 (the body). three.js
  // r111 keys its compiled programs by the material type and the text of
  // onBeforeCompile, not by `tinted`: tinted is only given to the Lambert
  // bodies, so two materials of one type never differ by it.
  function instanced(material, tinted) {
    material.onBeforeCompile = (shader) => {
      shader.vertexShader = 'attribute vec3 instColor;\nattribute float instAlpha;\nvarying vec3 vInstColor;\nvarying float vInstAlpha;\n' +
        (tinted ? 'attribute float tint;\nvarying float vTint;\n' : '') +
        shader.vertexShader.replace('#include <begin_vertex>',
          '#include <begin_vertex>\n  vInstColor = instColor;\n  vInstAlpha = instAlpha;\n' + (tinted ? '  vTint = tint;\n' : ''));
      shader.fragmentShader = 'varying vec3 vInstColor;\nvarying float vInstAlpha;\n' + (tinted ? 'varying float vTint;\n' : '') +
        shader.fragmentShader.replace('#include <color_fragment>',
          '#include <color_fragment>\n  diffuseColor.rgb *= ' + (tinted ? 'mix(vec3(1.0), vInstColor, vTint)' : 'vInstColor') + ';\n  diffuseColor.a *= vInstAlpha;\n');
    };
    return material;
  }

  // Non-indexed copies of geometries merged into one, each part's vertices
  // coloured `colour` and tinted by the instance colour when `tint`.
  function merged(parts) {
    const pos = [], nor = [], col = [], tint = [];
    for (const { geom, at, colour, tinted } of parts) {
      const g = geom.index ? geom.toNonIndexed() : geom;
      if (at) g.translate(at[0], at[1], at[2]);
      const p = g.attributes.position.array, n = g.attributes.normal.array;
      const c = new THREE.Color(colour);
      for (let i = 0; i < p.length; i += 3) {
        pos.push(p[i], p[i + 1], p[i + 2]); nor.push(n[i], n[i + 1], n[i + 2]);
        col.push(c.r, c.g, c.b); tint.push(tinted ? 1 : 0);
      }
    }
    const out = new THREE.BufferGeometry();
    out.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
    out.setAttribute('normal', new THREE.Float32BufferAttribute(nor, 3));
    out.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
    out.setAttribute('tint', new THREE.Float32BufferAttribute(tint, 1));
    return out;
  }

  function instancedMesh(geom, material, count) {
    const colours = new THREE.InstancedBufferAttribute(new Float32Array(count * 3).fill(1), 3);
    const alphas = new THREE.InstancedBufferAttribute(new Float32Array(count).fill(1), 1);
    geom.setAttribute('instColor', colours);
    geom.setAttribute('instAlpha', alphas);
    const m = new THREE.InstancedMesh(geom, material, count);
    m.frustumCulled = false;  // its bounding sphere is one instance's
    m.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    colours.setUsage(THREE.DynamicDrawUsage);
    return m;
  }

  const DEFAULT_GEOM = { arm: 0.23, rotor_radius: 0.14, body_height: 0.08, hubs: [[0.23, 0, 0], [0, 0.23, 0], [-0.23, 0, 0], [0, -0.23, 0]] };

  // A run's vehicles as a few draw calls whatever their number: per vehicle
  // class (the same arm, rotor radius, body height and hubs) one instanced
  // mesh of bodies (body, nose and arms merged), one of rotor discs and one
  // of failed rotors' discs (red, more opaque); the trails of every vehicle
  // one line geometry whose window of time is a uniform; the commands one
  // set of points; the prop-wash regions one geometry, written only while
  // shown. Nothing is allocated per frame.
  function buildFleet(run) {
    const classes = new Map();
    for (const v of run.vehicles) {
      const g = v.geom || DEFAULT_GEOM;
      v.g = g;
      const key = JSON.stringify([g.arm, g.rotor_radius, g.body_height, g.hubs]);
      if (!classes.has(key)) classes.set(key, { g, vehicles: [] });
      const c = classes.get(key);
      v.slot = c.vehicles.length;
      v.cls = c;
      c.vehicles.push(v);
      v.pose = new THREE.Object3D();
      v.pose.rotation.order = 'ZYX';
      v.colour3 = new THREE.Color(v.colour);
      // Rotors that fail at some time: their discs get a slot among the failed ones.
      v.failSlot = [];
    }
    const bodyMat = instanced(new THREE.MeshLambertMaterial({ vertexColors: THREE.VertexColors }), true);
    const discMat = instanced(new THREE.MeshBasicMaterial({ transparent: true, opacity: 0.45, side: THREE.DoubleSide, depthWrite: false }), false);
    const failMat = instanced(new THREE.MeshBasicMaterial({ transparent: true, opacity: 0.9, side: THREE.DoubleSide, depthWrite: false }), false);
    const objects = [];
    for (const c of classes.values()) {
      const g = c.g, n = c.vehicles.length;
      const body = merged([
        { geom: new THREE.BoxBufferGeometry(0.12, 0.12, g.body_height), colour: 0xffffff, tinted: true },
        { geom: new THREE.BoxBufferGeometry(0.06, 0.03, 0.03), at: [0.09, 0, 0], colour: 0xffffff },
        { geom: new THREE.BoxBufferGeometry(2 * g.arm, 0.02, 0.015), colour: 0x30343b },
        { geom: new THREE.BoxBufferGeometry(0.02, 2 * g.arm, 0.015), colour: 0x30343b },
      ]);
      c.bodies = instancedMesh(body, bodyMat, n);
      c.hubMatrices = g.hubs.map((h) => new THREE.Matrix4().makeTranslation(h[0], h[1], h[2] + g.body_height / 2 + 0.01));
      c.discs = instancedMesh(new THREE.CircleBufferGeometry(g.rotor_radius, 24), discMat, n * g.hubs.length);
      let failing = 0;
      for (const v of c.vehicles)
        g.hubs.forEach((h, r) => {
          let fails = false;
          if (v.lambda) for (let i = r; i < v.lambda.length; i += 4) if (v.lambda[i] < 0.999) { fails = true; break; }
          v.failSlot[r] = fails ? failing++ : -1;
        });
      c.failed = failing ? instancedMesh(new THREE.CircleBufferGeometry(g.rotor_radius, 24), failMat, failing) : null;
      if (c.failed) for (let k = 0; k < failing; ++k) c.failed.geometry.attributes.instColor.setXYZ(k, 0.949, 0.078, 0.063);
      objects.push(c.bodies, c.discs);
      if (c.failed) objects.push(c.failed);
    }
    run.classes = [...classes.values()];
    // Trails: one line geometry, laid out time-major (segment j of every
    // vehicle, then segment j + 1, ...), so that the trail of the last
    // TRAIL_S seconds is one contiguous draw range, nothing written per
    // frame. Segment j joins kept rows j * ts and (j + 1) * ts: a large
    // swarm's trail keeps every ts-th row, at most TRAIL_SEGMENTS segments drawn.
    const nv = run.vehicles.length;
    const perS = run.n > 1 ? (run.n - 1) / Math.max(1e-9, run.t[run.n - 1] - run.t[0]) : 1;
    const ts = Math.max(1, Math.ceil(nv * perS * TRAIL_S / TRAIL_SEGMENTS));
    const segs = Math.max(0, Math.floor((run.n - 1) / ts));
    const tp = new Float32Array(nv * segs * 6), tc = new Float32Array(nv * segs * 6);
    run.vehicles.forEach((v, k) => {
      for (let j = 0; j < segs; ++j) {
        const o = (j * nv + k) * 6, a = j * ts * 3, b = (j + 1) * ts * 3;
        for (let c = 0; c < 3; ++c) { tp[o + c] = v.pos[a + c]; tp[o + 3 + c] = v.pos[b + c]; }
      }
    });
    const tg = new THREE.BufferGeometry();
    tg.setAttribute('position', new THREE.BufferAttribute(tp, 3));
    tg.setAttribute('color', new THREE.BufferAttribute(tc, 3));
    tg.setDrawRange(0, 0);
    const trails = new THREE.LineSegments(tg, new THREE.LineBasicMaterial({ vertexColors: THREE.VertexColors }));
    trails.frustumCulled = false;
    trails.userData = { ts, segs, nv };
    // Commands: a point per vehicle.
    const cg = new THREE.BufferGeometry();
    cg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(nv * 3), 3).setUsage(THREE.DynamicDrawUsage));
    cg.setAttribute('color', new THREE.BufferAttribute(new Float32Array(nv * 3), 3));
    const cmds = new THREE.Points(cg, new THREE.PointsMaterial({ size: 7, sizeAttenuation: false, vertexColors: THREE.VertexColors }));
    cmds.frustumCulled = false;
    cmds.visible = false;
    // Prop-wash regions: a truncated cone of WAKE_SEGMENTS sides per rotor.
    const rotors = run.vehicles.reduce((s, v) => s + v.g.hubs.length, 0);
    const wg = new THREE.BufferGeometry();
    wg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(rotors * WAKE_SEGMENTS * 18), 3).setUsage(THREE.DynamicDrawUsage));
    const wakes = new THREE.Mesh(wg, new THREE.MeshBasicMaterial({ color: 0x7fd1ff, transparent: true, opacity: 0.12, side: THREE.DoubleSide, depthWrite: false }));
    wakes.frustumCulled = false;
    wakes.visible = false;
    run.fleet = { objects: objects.concat([trails, cmds, wakes]), trails, cmds, wakes };
  }
  const WAKE_SEGMENTS = 20, TRAIL_S = 10, TRAIL_SEGMENTS = 8000;

  // Collision and crash marks: a ring where the vehicle was, for 5 s after,
  // a collision's in the colour of its class (COLLISION_CLASSES).
  const ringGeometry = () => (ringGeometry.g = ringGeometry.g || new THREE.RingBufferGeometry(0.18, 0.25, 32));
  const ringMaterials = {};
  function ringMaterial(colour) {
    if (!ringMaterials[colour]) ringMaterials[colour] = new THREE.MeshBasicMaterial({ color: colour, side: THREE.DoubleSide, transparent: true, opacity: 0.95, depthWrite: false });
    return ringMaterials[colour];
  }
  function buildMarks(run) {
    run.marks = [];
    for (const e of run.events) {
      if (e.kind !== 'collision' && e.kind !== 'crash') continue;
      const v = run.vehicles.find((x) => x.name === e.vehicle);
      if (!v) continue;
      const [i, f] = locate(run, e.t);
      const colour = eventColour(e);
      const ring = new THREE.Mesh(ringGeometry(), ringMaterial(colour));
      ring.position.set(sample(v.pos, 3, i, f, 0), sample(v.pos, 3, i, f, 1), sample(v.pos, 3, i, f, 2));
      ring.visible = false;
      run.marks.push({ t: e.t, ring, kind: e.kind, cls: e.class || null, vehicle: e.vehicle, colour });
    }
  }

  function placeRunObjects() {
    for (const run of R.runs) {
      const scene = overlay ? scenes[0] : scenes[run.k];
      for (const o of run.fleet.objects) scene.add(o);
      for (const m of run.marks) scene.add(m.ring);
      const runColour = new THREE.Color(run.colour);
      const tc = run.fleet.trails.geometry.attributes.color, cc = run.fleet.cmds.geometry.attributes.color;
      const { segs, nv } = run.fleet.trails.userData;
      run.vehicles.forEach((v, k) => {
        v.drawColour = overlay ? runColour : v.colour3;
        const c = v.drawColour;
        for (let j = 0; j < segs; ++j) { tc.setXYZ((j * nv + k) * 2, c.r, c.g, c.b); tc.setXYZ((j * nv + k) * 2 + 1, c.r, c.g, c.b); }
        cc.setXYZ(k, c.r, c.g, c.b);
      });
      tc.needsUpdate = cc.needsUpdate = true;
      for (const v of run.vehicles) v.shownState = null;  // colours written again on the next pose
    }
    dirty = true;
  }

  const tmpMatrix = new THREE.Matrix4();
  const DOWN_TINT = new THREE.Color(0x661111);

  // Poses of every run at the page's time: the instances' matrices, the
  // colours of the discs and bodies where they change, the trails' window.
  function updatePoses() {
    const trailS = $('trails').checked ? TRAIL_S : 0, showWake = $('propwash').checked, showCmd = $('commands').checked;
    for (const run of R.runs) {
      const tl = localTime(run, R.time);
      run.localTime = tl;
      const [i, f] = locate(run, tl);
      const fl = run.fleet;
      // The trail: the segments from TRAIL_S before to the kept row at or before now.
      const tu = fl.trails.userData;
      fl.trails.visible = trailS > 0;
      if (trailS > 0) {
        const [i0] = locate(run, tl - trailS);
        const j0 = Math.ceil(i0 / tu.ts), j1 = Math.min(tu.segs, Math.floor(i / tu.ts));
        fl.trails.geometry.setDrawRange(j0 * tu.nv * 2, Math.max(0, j1 - j0) * tu.nv * 2);
      }
      const cp = fl.cmds.geometry.attributes.position;
      fl.cmds.visible = showCmd;
      run.vehicles.forEach((v, k) => {
        const pose = v.pose, c = v.cls;
        pose.position.set(sample(v.pos, 3, i, f, 0), sample(v.pos, 3, i, f, 1), sample(v.pos, 3, i, f, 2));
        if (v.att) pose.rotation.set(sample(v.att, 3, i, f, 0), sample(v.att, 3, i, f, 1), sample(v.att, 3, i, f, 2), 'ZYX');
        pose.updateMatrix();
        c.bodies.setMatrixAt(v.slot, pose.matrix);
        const down = v.down_t !== null && v.down_t !== undefined && tl >= v.down_t;
        const nr = v.g.hubs.length;
        // The state whose colours are drawn: down, and each rotor failed or not.
        let state = down ? 1 : 0;
        for (let r = 0; r < nr; ++r) if (v.lambda && v.lambda[i * 4 + r] < 0.999) state |= 2 << r;
        for (let r = 0; r < nr; ++r) {
          tmpMatrix.multiplyMatrices(pose.matrix, c.hubMatrices[r]);
          const failedNow = (state & (2 << r)) !== 0, fs = v.failSlot[r];
          c.discs.setMatrixAt(v.slot * nr + r, tmpMatrix);
          if (fs >= 0) {
            if (failedNow) c.failed.setMatrixAt(fs, tmpMatrix); else c.failed.setMatrixAt(fs, ZERO);
          }
        }
        if (state !== v.shownState) {
          v.shownState = state;
          const col = v.drawColour;
          const bc = c.bodies.geometry.attributes.instColor;
          if (down) bc.setXYZ(v.slot, 0.35 * col.r + DOWN_TINT.r, 0.35 * col.g + DOWN_TINT.g, 0.35 * col.b + DOWN_TINT.b);
          else bc.setXYZ(v.slot, col.r, col.g, col.b);
          bc.needsUpdate = true;
          const dc = c.discs.geometry.attributes.instColor, da = c.discs.geometry.attributes.instAlpha;
          for (let r = 0; r < nr; ++r) {
            const failedNow = (state & (2 << r)) !== 0;
            dc.setXYZ(v.slot * nr + r, col.r, col.g, col.b);
            // A failed rotor's disc is drawn by the failed mesh (red), not here.
            da.setX(v.slot * nr + r, failedNow && v.failSlot[r] >= 0 ? 0 : 1);
          }
          dc.needsUpdate = da.needsUpdate = true;
        }
        if (v.cmd && showCmd) cp.setXYZ(k, v.cmd[i * 3], v.cmd[i * 3 + 1], v.cmd[i * 3 + 2]);
      });
      cp.needsUpdate = showCmd;
      for (const c of run.classes) {
        c.bodies.instanceMatrix.needsUpdate = c.discs.instanceMatrix.needsUpdate = true;
        if (c.failed) c.failed.instanceMatrix.needsUpdate = true;
      }
      updateWakes(run, showWake);
      for (const m of run.marks) m.ring.visible = tl >= m.t && tl < m.t + 5;
    }
    dirty = true;
  }
  const ZERO = new THREE.Matrix4().makeScale(0, 0, 0);

  // The prop-wash region of worlds' model (vehicles/propwash.h): under each
  // rotor along its axis, out to cutoff_widths wake widths, a width of
  // R + spreading_rate * s at distance s; drawn down to the floor.
  const wakeP = new THREE.Vector3();
  function updateWakes(run, show) {
    const pw = run.d.propwash;
    const on = !!(show && pw && pw.enabled);
    const w = run.fleet.wakes;
    w.visible = on;
    if (!on) return;
    const p = w.geometry.attributes.position, a = p.array;
    let o = 0;
    const put = (m, x, y, z) => { wakeP.set(x, y, z).applyMatrix4(m); a[o++] = wakeP.x; a[o++] = wakeP.y; a[o++] = wakeP.z; };
    for (const v of run.vehicles) {
      const R0 = v.g.rotor_radius, m = v.pose.matrix;
      const len = Math.max(0.05, v.pose.position.z);
      const top = pw.cutoff_widths * R0, bottom = pw.cutoff_widths * (R0 + pw.spreading_rate * len);
      for (const h of v.g.hubs)
        for (let s = 0; s < WAKE_SEGMENTS; ++s) {
          const a0 = 2 * Math.PI * s / WAKE_SEGMENTS, a1 = 2 * Math.PI * (s + 1) / WAKE_SEGMENTS;
          const c0 = Math.cos(a0), s0 = Math.sin(a0), c1 = Math.cos(a1), s1 = Math.sin(a1);
          const z0 = h[2], z1 = h[2] - len;
          put(m, h[0] + top * c0, h[1] + top * s0, z0); put(m, h[0] + bottom * c0, h[1] + bottom * s0, z1); put(m, h[0] + top * c1, h[1] + top * s1, z0);
          put(m, h[0] + top * c1, h[1] + top * s1, z0); put(m, h[0] + bottom * c0, h[1] + bottom * s0, z1); put(m, h[0] + bottom * c1, h[1] + bottom * s1, z1);
        }
    }
    p.needsUpdate = true;
  }

  // ------------------------------------------------------------ cameras

  function roomOf() { return R.runs[0].d.scene.room; }
  // The box the vehicles fly in (every run, every kept row), which the
  // free and perspective cameras frame; the room when nothing flies.
  function flightBox() {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const run of R.runs) for (const v of run.vehicles) for (let i = 0; i < v.pos.length; ++i) {
      const x = v.pos[i], c = i % 3;
      if (isFinite(x)) { lo[c] = Math.min(lo[c], x); hi[c] = Math.max(hi[c], x); }
    }
    if (!isFinite(lo[0])) { const [X, Y, Z] = roomOf(); return { lo: [-X / 2, -Y / 2, 0], hi: [X / 2, Y / 2, Z] }; }
    return { lo, hi };
  }
  function setCamera(mode) {
    cameraMode = mode;
    const [X, Y] = roomOf();
    controls.enabled = !mode.startsWith('follow:');
    const b = flightBox();
    const c = [0, 1, 2].map((i) => (b.lo[i] + b.hi[i]) / 2);
    // Narrow tiles (runs side by side) need the camera further back to hold the same width.
    const vp = viewports()[0];
    const narrow = Math.max(1, 1.4 / Math.max(0.1, vp.w / Math.max(1, vp.h)));
    const span = (Math.max(b.hi[0] - b.lo[0], b.hi[1] - b.lo[1], 1.0) + 1.0) * narrow;
    camera.up.set(0, 0, 1);
    if (mode === 'birdseye') {
      // Straight down on the room (a hair off vertical, so that "up" on screen is +y).
      camera.position.set(0, -0.001, 1.1 * narrow * Math.max(X, Y) / (2 * Math.tan(camera.fov * Math.PI / 360)));
      controls.target.set(0, 0, 0);
    } else if (mode === 'perspective') {
      // As the videos' perspective camera: from a corner, the whole room.
      camera.position.set(0.7 * X, -0.9 * Y, 0.9 * Math.max(X, Y));
      controls.target.set(0, 0, 0.5);
    } else if (mode === 'free') {
      camera.position.set(c[0] + 0.55 * span, c[1] - 1.0 * span, c[2] + 0.75 * span);
      controls.target.set(c[0], c[1], Math.max(0, c[2] - 0.3));
    }
    controls.update();
    dirty = true;
  }
  // Behind and above the vehicle, looking where it heads.
  function followCamera(run) {
    const name = cameraMode.slice(7);
    const v = run.vehicles.find((x) => x.name === name) || run.vehicles[0];
    const p = v.pose.position, yaw = v.pose.rotation.z;
    camera.up.set(0, 0, 1);
    camera.position.set(p.x - 1.6 * Math.cos(yaw), p.y - 1.6 * Math.sin(yaw), p.z + 0.9);
    camera.lookAt(p.x, p.y, p.z);
  }

  // Viewports: one per run side by side (two columns, as compare.mp4), or one.
  function viewports() {
    const c = renderer.domElement, W = c.clientWidth, H = c.clientHeight;
    const n = overlay ? 1 : R.runs.length;
    const cols = n <= 3 ? n : 2, rows = Math.ceil(n / cols);
    const out = [];
    for (let k = 0; k < n; ++k) {
      const col = k % cols, row = Math.floor(k / cols);
      out.push({ k, x: Math.floor(col * W / cols), y: Math.floor(row * H / rows), w: Math.floor(W / cols), h: Math.floor(H / rows), H });
    }
    return out;
  }

  function render() {
    const c = renderer.domElement;
    const W = c.clientWidth, H = c.clientHeight;
    const pr = renderer.getPixelRatio();
    if (c.width !== Math.floor(W * pr) || c.height !== Math.floor(H * pr)) renderer.setSize(W, H, false);
    const vps = viewports();
    // Scissors only for tiles: a scissored clear of the whole canvas is a
    // drawn quad in software rendering, not a fast clear.
    renderer.setScissorTest(vps.length > 1);
    let calls = 0, triangles = 0;
    for (const vp of vps) {
      const run = R.runs[vp.k];
      renderer.setViewport(vp.x, vp.H - vp.y - vp.h, vp.w, vp.h);
      renderer.setScissor(vp.x, vp.H - vp.y - vp.h, vp.w, vp.h);
      camera.aspect = vp.w / Math.max(1, vp.h);
      camera.updateProjectionMatrix();
      if (cameraMode.startsWith('follow:')) followCamera(run);
      renderer.render(scenes[vp.k], camera);
      calls += renderer.info.render.calls; triangles += renderer.info.render.triangles;
    }
    R.lastCalls = calls; R.lastTriangles = triangles;
    if (!R.playing) updateTileLabels(vps);
    dirty = false;
  }
  // The label of each tile: written again only when its text changes (a
  // page's layout per frame costs more than the frame in software rendering).
  let tileKey = '';
  function updateTileLabels(vps) {
    const runsOf = (vp) => (overlay ? R.runs : [R.runs[vp.k]]);
    const key = vps.map((vp) => vp.x + ',' + vp.y + ':' + runsOf(vp).map((r) => r.k + (r.localTime >= r.end && R.time + r.shift > r.end ? 'e' : '')).join('/')).join(';');
    if (key !== tileKey) {
      tileKey = key;
      $('tiles').innerHTML = vps.map((vp) => '<div style="left:' + (vp.x + 4) + 'px;top:' + (vp.y + 4) + 'px">' + runsOf(vp).map((r) => {
        const ended = r.localTime >= r.end && R.time + r.shift > r.end;
        return '<span style="color:' + r.colour + '">\u25a0</span> ' + esc(r.label) + ' t = <span class="tt" data-k="' + r.k + '"></span> s' +
          (ended ? ' <span class="ended">(ended at ' + r.end.toFixed(2) + ' s)</span>' : '');
      }).join('<br>') + '</div>').join('');
      tileTimes = [...$('tiles').querySelectorAll('.tt')].map((el) => [el, R.runs[parseInt(el.dataset.k, 10)], '']);
    }
    for (const tt of tileTimes) {
      const text = tt[1].localTime.toFixed(2);
      if (text !== tt[2]) { tt[0].textContent = text; tt[2] = text; }
    }
  }
  let tileTimes = [];
  const esc = (s) => String(s).replace(/[&<>"]/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' }[c]));

  // ------------------------------------------------------------ timeline

  function frameStep() {
    let dt = Infinity;
    for (const run of R.runs) if (run.n > 1) dt = Math.min(dt, (run.t[run.n - 1] - run.t[0]) / (run.n - 1));
    return isFinite(dt) ? dt : 0.1;
  }
  // The page's text, slider and plot cursors follow the clock at most
  // DOM_HZ times a second while it plays (each change is a layout and a
  // repaint of the page, which in software rendering costs more than the 3D
  // frame), at once when it is set (scrubbed, stepped, paused).
  const DOM_HZ = 10;
  let domShown = -Infinity;
  function updateDom(now) {
    domShown = now;
    $('scrub').value = R.time;
    const parts = R.runs.length > 1 ? ' (failure-aligned clock)' : '';
    $('clock').textContent = 't = ' + R.time.toFixed(2) + ' / ' + R.duration.toFixed(2) + ' s' + parts;
    drawCursors();
    updateTileLabels(viewports());
  }
  function setTime(tau, playing) {
    R.time = Math.min(Math.max(tau, 0), R.duration);
    updatePoses();
    const now = performance.now();
    if (!playing || now - domShown >= 1000 / DOM_HZ) updateDom(now);
  }
  R.setTime = setTime;
  // Milliseconds to pose and draw one frame at time tau (the benchmark's figure).
  R.frameCost = (tau) => { const t0 = performance.now(); setTime(tau); render(); renderer.getContext().finish(); return performance.now() - t0; };
  R.play = () => { R.playing = true; $('play').innerHTML = '&#10074;&#10074;'; lastFrame = performance.now(); };
  R.pause = () => { R.playing = false; $('play').innerHTML = '&#9654;'; if (R.runs.length) updateDom(performance.now()); };
  R.step = (n) => { R.pause(); setTime(R.time + n * frameStep()); };
  // What is drawn: each run's vehicles where their instances are now (read
  // back from the instanced meshes' matrices), and the collision marks shown.
  R.drawn = () => R.runs.map((run) => ({
    label: run.label, time: run.localTime, shift: run.shift,
    vehicles: run.vehicles.map((v) => {
      const m = v.cls.bodies.instanceMatrix.array, o = v.slot * 16, r = v.pose.rotation;
      return { name: v.name, x: m[o + 12], y: m[o + 13], z: m[o + 14], roll: r.x, pitch: r.y, yaw: r.z };
    }),
    propwash: wakeExtent(run),
    marks: run.marks.filter((mk) => mk.ring.visible && mk.ring.parent).map((mk) => ({
      kind: mk.kind, class: mk.cls, vehicle: mk.vehicle, t: mk.t, colour: '#' + mk.ring.material.color.getHexString(),
      x: mk.ring.position.x, y: mk.ring.position.y, z: mk.ring.position.z,
    })),
  }));
  // The prop-wash regions drawn: how many, and the lowest and highest
  // points of their geometry (null while hidden).
  function wakeExtent(run) {
    const w = run.fleet.wakes;
    if (!w.visible) return null;
    const a = w.geometry.attributes.position.array;
    let lo = Infinity, hi = -Infinity;
    for (let j = 2; j < a.length; j += 3) { lo = Math.min(lo, a[j]); hi = Math.max(hi, a[j]); }
    return { regions: a.length / (WAKE_SEGMENTS * 18), z_min: lo, z_max: hi };
  }
  // Draw calls and triangles of the last frame (the benchmark prints them).
  R.renderInfo = () => ({ calls: R.lastCalls, triangles: R.lastTriangles });

  let lastFrame = 0;
  function loop(now) {
    if (R.playing) {
      const dt = Math.min(0.1, (now - lastFrame) / 1000) * parseFloat($('speed').value);
      if (R.time + dt >= R.duration) { setTime(R.duration); R.pause(); } else setTime(R.time + dt, true);
    }
    lastFrame = now;
    if (dirty) render();
    R.frames = (R.frames || 0) + 1;
    requestAnimationFrame(loop);
  }

  function buildTimeline() {
    const s = $('scrub');
    s.max = R.duration;
    s.step = 'any';
    s.addEventListener('input', () => { const tau = parseFloat(s.value); R.pause(); setTime(tau); });
    $('play').addEventListener('click', () => (R.playing ? R.pause() : R.play()));
    $('step-back').addEventListener('click', () => R.step(-1));
    $('step-fwd').addEventListener('click', () => R.step(1));
    document.addEventListener('keydown', (e) => {
      if (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
      if (e.key === ' ') { e.preventDefault(); R.playing ? R.pause() : R.play(); }
      if (e.key === 'ArrowLeft') { e.preventDefault(); R.step(-1); }
      if (e.key === 'ArrowRight') { e.preventDefault(); R.step(1); }
    });
    const marks = $('marks'), list = $('events');
    const all = [];
    for (const run of R.runs) for (const e of run.events) all.push({ run, e, tau: e.t - run.shift });
    all.sort((a, b) => a.tau - b.tau);
    const titleOf = ({ run, e }) => (R.runs.length > 1 ? run.label + ': ' : '') + e.kind + ' ' + e.vehicle + ' at ' +
      e.t.toFixed(2) + ' s' + (e.detail ? ' \u2014 ' + e.detail : '');
    const kindOf = (e) => (e.kind === 'collision' ? 'collision:' + collisionClass(e) : e.kind);
    // One mark per moment and kind on the timeline (the runs' failures
    // coincide on the aligned clock); every event in the list.
    const byMoment = new Map();
    for (const ev of all) {
      const key = kindOf(ev.e) + '@' + ev.tau.toFixed(3);
      if (!byMoment.has(key)) byMoment.set(key, []);
      byMoment.get(key).push(ev);
    }
    for (const evs of byMoment.values()) {
      const { e, tau } = evs[0];
      if (tau > R.duration + 1e-9) continue;  // after the rows there are (a time series cut short)
      const m = document.createElement('div');
      m.style.left = (100 * tau / Math.max(R.duration, 1e-9)) + '%';
      m.style.background = eventColour(e);
      m.title = evs.map(titleOf).join('\n');
      m.dataset.t = tau;
      m.dataset.kind = e.kind;
      if (e.kind === 'collision') { m.dataset.class = collisionClass(e); m.classList.add('collision'); }
      m.addEventListener('click', () => { R.pause(); setTime(tau); });
      marks.appendChild(m);
    }
    for (const ev of all) {
      const li = document.createElement('li');
      const late = ev.tau > R.duration + 1e-9 ? ' (after the end of the time series)' : '';
      li.innerHTML = '<span style="color:' + eventColour(ev.e) + '">\u25cf</span> ' + esc(titleOf(ev) + late);
      li.addEventListener('click', () => { R.pause(); setTime(ev.tau); });
      list.appendChild(li);
    }
    if (!all.length) list.innerHTML = '<li>none</li>';
    // What the page drew: a mark per moment, the collisions with their class.
    R.timelineMarks = [...marks.children].map((m) => ({ t: parseFloat(m.dataset.t), kind: m.dataset.kind, class: m.dataset.class || null, colour: m.style.background }));
    R.collisions = all.filter((ev) => ev.e.kind === 'collision').map((ev) => ({
      run: ev.run.label, vehicle: ev.e.vehicle, t: ev.e.t, tau: ev.tau, class: collisionClass(ev.e), detail_class: ev.e.class || null,
      with: ev.e.with || null, colour: eventColour(ev.e),
    }));
    buildLegend(all);
  }

  // The legend of the marks' colours (timeline and 3D rings): the kinds of
  // event there are, a collision's by class.
  function buildLegend(all) {
    const host = $('legend3d');
    const entries = [];
    const seen = new Set();
    for (const { e } of all) {
      const key = e.kind === 'collision' ? 'collision:' + collisionClass(e) : e.kind;
      if (seen.has(key)) continue;
      seen.add(key);
      const text = e.kind === 'collision' ? 'collision: ' + COLLISION_CLASSES[collisionClass(e)][1] : e.kind.replace('_', ' ');
      entries.push({ key, colour: eventColour(e), text, collision: e.kind === 'collision' });
    }
    entries.sort((a, b) => (a.collision - b.collision) || a.key.localeCompare(b.key));
    R.legend = entries.map((x) => ({ key: x.key, colour: x.colour, text: x.text }));
    host.hidden = !entries.length;
    host.innerHTML = '<b>marks</b>' + entries.map((x) => '<div data-key="' + esc(x.key) + '"><span style="background:' + x.colour + '"></span>' + esc(x.text) + '</div>').join('') +
      (entries.some((x) => x.collision) ? '<div class="note">rings: where a collision or crash was, for 5 s</div>' : '');
  }

  // ------------------------------------------------------------ plots

  const plots = [];
  function focusRun() { return R.runs[parseInt($('focus-run').value, 10) || 0]; }
  function focusVehicle() { const r = focusRun(); return r.vehicles[parseInt($('focus-vehicle').value, 10) || 0] || r.vehicles[0]; }

  // Each plot: a title, unit and its series [{run, values(i) -> y, width, colour, label}] against the page's clock.
  function plotSeries() {
    const r = focusRun(), v = focusVehicle();
    const deg = 180 / Math.PI;
    const list = [];
    list.push({ title: 'd_min', unit: 'm', series: R.runs.filter((x) => x.dmin).map((x) => ({ run: x, y: (i) => x.dmin[i], colour: x.colour, label: x.label })) });
    if (v && v.att) list.push({ title: 'attitude of ' + v.name + ' (' + r.label + ')', unit: 'deg', series: ['roll', 'pitch', 'yaw'].map((n, c) => ({ run: r, y: (i) => v.att[i * 3 + c] * deg, colour: ['#ff6b6b', '#51cf66', '#74c0fc'][c], label: n })) });
    if (v && v.thrust) list.push({ title: 'thrusts of ' + v.name + ' (' + r.label + ')', unit: 'N', series: [0, 1, 2, 3].map((c) => ({ run: r, y: (i) => v.thrust[i * 4 + c], colour: ['#ffa94d', '#63e6be', '#f783ac', '#a5d8ff'][c], label: 'T' + (c + 1) })) });
    const est = r.vehicles.filter((x) => x.lambda_hat);
    if (est.length > 8) {
      // A swarm's estimates: the band from the lowest to the highest, and the
      // plotted vehicle's line (64 lines would be a smear, and slow to draw).
      const lo = new Float32Array(r.n).fill(Infinity), hi = new Float32Array(r.n).fill(-Infinity);
      for (const x of est) for (let i = 0; i < r.n; ++i) { const y = x.lambda_hat[i]; if (y < lo[i]) lo[i] = y; if (y > hi[i]) hi[i] = y; }
      const series = [{ run: r, band: true, y: (i) => lo[i], y2: (i) => hi[i], colour: 'rgba(160,160,160,0.45)', label: est.length + ' vehicles (min\u2013max)' }];
      if (v && v.lambda_hat) series.push({ run: r, y: (i) => v.lambda_hat[i], colour: v.colour, label: v.name });
      list.push({ title: '\u03bb\u0302 (' + r.label + ')', unit: '1', series });
    } else if (est.length) {
      list.push({ title: '\u03bb\u0302 (' + r.label + ')', unit: '1', series: est.map((x) => ({ run: r, y: (i) => x.lambda_hat[i], colour: x.colour, label: x.name })) });
    }
    return list;
  }

  function buildPlots() {
    const host = $('plots');
    host.innerHTML = '';
    plots.length = 0;
    for (const spec of plotSeries()) {
      // The curves drawn once on a canvas, the cursor a line above it moved
      // by a transform (nothing drawn again per frame).
      const wrap = document.createElement('div');
      wrap.className = 'plot';
      const c = document.createElement('canvas'), cursor = document.createElement('div'), line = document.createElement('div');
      cursor.className = 'cursor';
      line.className = 'line';
      cursor.appendChild(line);
      cursor.title = spec.title + ' [' + spec.unit + ']; click: go to that time';
      wrap.appendChild(c);
      wrap.appendChild(cursor);
      host.appendChild(wrap);
      const p = { spec, canvas: c, cursor, line, shownX: null };
      cursor.addEventListener('click', (e) => {
        const rect = cursor.getBoundingClientRect();
        const x = (e.clientX - rect.left) * (c.width / rect.width);
        R.pause();
        setTime(p.t0 + (x - p.left) / (p.w) * (p.t1 - p.t0));
      });
      plots.push(p);
    }
    drawPlots();
  }

  function drawPlots() {
    for (const p of plots) {
      const c = p.canvas;
      c.width = c.clientWidth || 380;
      c.height = c.clientHeight || 130;
      // A canvas drawn once and rastered on the CPU (willReadFrequently):
      // in software rendering a GPU canvas's paths go through SwiftShader,
      // seconds for a swarm's.
      const g = c.getContext('2d', { willReadFrequently: true });
      const left = 44, right = 6, bottom = 16;
      g.font = '10px DejaVu Sans, sans-serif';
      // The legend beside the title when it fits, else on a line of its own.
      const titleText = p.spec.title + ' [' + p.spec.unit + ']';
      const legend = p.spec.series;
      const legendW = legend.reduce((w, s) => w + g.measureText(s.label).width + 14, 0);
      const twoLines = left + g.measureText(titleText).width + 12 + legendW > c.width - right;
      const top = twoLines ? 28 : 16;
      p.left = left; p.w = c.width - left - right; p.t0 = 0; p.t1 = R.duration;
      let lo = Infinity, hi = -Infinity;
      for (const s of p.spec.series) for (const f of s.band ? [s.y, s.y2] : [s.y]) for (let i = 0; i < s.run.n; ++i) { const y = f(i); if (isFinite(y)) { lo = Math.min(lo, y); hi = Math.max(hi, y); } }
      if (!isFinite(lo)) { lo = 0; hi = 1; }
      if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
      const pad = 0.05 * (hi - lo); lo -= pad; hi += pad;
      const X = (tau) => left + (tau - p.t0) / Math.max(1e-9, p.t1 - p.t0) * p.w;
      const Y = (y) => top + (1 - (y - lo) / (hi - lo)) * (c.height - top - bottom);
      g.fillStyle = '#1f2227'; g.fillRect(0, 0, c.width, c.height);
      g.strokeStyle = '#3a3d44'; g.strokeRect(left, top, p.w, c.height - top - bottom);
      g.fillStyle = '#aaa'; g.font = '10px DejaVu Sans, sans-serif';
      g.fillText(hi.toPrecision(3), 2, top + 8); g.fillText(lo.toPrecision(3), 2, c.height - bottom);
      g.fillText(titleText, left, 11);
      let lx = c.width - right;
      const ly = twoLines ? 16 : 4;
      for (const s of legend.slice().reverse()) {
        const w = g.measureText(s.label).width + 14; lx -= w;
        g.fillStyle = s.colour; g.fillRect(lx, ly, 8, 8); g.fillStyle = '#ccc'; g.fillText(s.label, lx + 10, ly + 7);
      }
      for (const s of p.spec.series) {
        if (s.band) {
          g.fillStyle = s.colour; g.beginPath();
          for (let i = 0; i < s.run.n; ++i) g.lineTo(X(s.run.t[i] - s.run.shift), Y(isFinite(s.y2(i)) ? s.y2(i) : lo));
          for (let i = s.run.n - 1; i >= 0; --i) g.lineTo(X(s.run.t[i] - s.run.shift), Y(isFinite(s.y(i)) ? s.y(i) : lo));
          g.fill();
          continue;
        }
        g.strokeStyle = s.colour; g.lineWidth = 1.2; g.beginPath();
        let pen = false;
        for (let i = 0; i < s.run.n; ++i) {
          const y = s.y(i);
          if (!isFinite(y)) { pen = false; continue; }
          const x = X(s.run.t[i] - s.run.shift);
          if (pen) g.lineTo(x, Y(y)); else g.moveTo(x, Y(y));
          pen = true;
        }
        g.stroke();
      }
      p.X = X;
      p.top = top; p.bottom = c.height - bottom; p.shownX = null;
    }
    drawCursors();
  }
  function drawCursors() {
    for (const p of plots) {
      if (!p.X) continue;
      const x = Math.round(p.X(R.time));
      if (x === p.shownX) continue;
      p.shownX = x;
      p.line.style.top = p.top + 'px';
      p.line.style.height = (p.bottom - p.top) + 'px';
      p.line.style.transform = 'translateX(' + x + 'px)';
    }
  }
  // Each plot's cursor: its time on the page's clock (the tests read it).
  R.plotCursors = () => plots.map((p) => ({ title: p.spec.title, x: p.shownX, time: p.t0 + (p.shownX - p.left) / p.w * (p.t1 - p.t0) }));

  // ------------------------------------------------------------ compare table

  function buildTable(table, labels) {
    if (!table) return;
    $('table-wrap').hidden = false;
    const t = $('table');
    let h = '<tr><th>figure</th>' + labels.map((l, k) => '<th style="color:' + RUN_COLOURS[k % RUN_COLOURS.length] + '">' + esc(l) + '</th>').join('') + '<th></th></tr>';
    for (const row of table) {
      h += '<tr><td>' + esc(row.figure) + '</td>' + labels.map((l) => {
        const v = row.values[l];
        const x = Number(v);
        return '<td>' + (v === undefined ? '' : v !== '' && isFinite(x) ? String(Number(x.toPrecision(4))) : esc(v)) + '</td>';
      }).join('') + '<td>' + esc(row.unit) + '</td></tr>';
    }
    t.innerHTML = h;
  }

  // ------------------------------------------------------------ run / compare page

  // The 3D view's WebGL context, and whether it renders in software
  // (SwiftShader, llvmpipe): there it is made without multisampling, which
  // costs most of a frame, at a pixel ratio of 1. One context is made (a
  // context costs a second in software), without multisampling; on a GPU,
  // where a context is cheap, it is made again on a fresh canvas with it.
  function makeRenderer() {
    // An opaque canvas (alpha: false): the compositor copies it instead of
    // blending it over the page, a large part of a frame in software.
    const attrs = { alpha: false, antialias: false, depth: true, stencil: false, premultipliedAlpha: true, preserveDrawingBuffer: false };
    let canvas = $('view3d');
    let gl = canvas.getContext('webgl', attrs);
    let name = '';
    try {
      const ext = gl && gl.getExtension('WEBGL_debug_renderer_info');
      name = ext ? String(gl.getParameter(ext.UNMASKED_RENDERER_WEBGL)) : '';
    } catch (e) { name = ''; }
    R.gpu = name;
    R.software = /swiftshader|llvmpipe|softpipe|software/i.test(name);
    if (gl && !R.software) {
      const fresh = document.createElement('canvas');
      fresh.id = 'view3d';
      canvas.replaceWith(fresh);
      canvas = fresh;
      gl = canvas.getContext('webgl', Object.assign({}, attrs, { antialias: true })) || canvas.getContext('webgl', attrs);
    }
    const r = new THREE.WebGLRenderer({ canvas, context: gl || undefined, alpha: false, antialias: !R.software });
    r.setPixelRatio(R.software ? 1 : window.devicePixelRatio || 1);
    return r;
  }

  async function initRuns(m) {
    const mark = (what) => { R.timing[what] = Math.round(performance.now()); };
    mark('start');
    const data = [];
    for (const entry of m.runs) {
      if (entry.problem) continue;
      try {
        await loadScript(entry.file);
      } catch (e) {
        showProblems([e.message]);
        continue;
      }
      const d = window.RAVEN_DATA[entry.name];
      if (!d || !d.t || !d.t.length || !d.vehicles) { showProblems([entry.file + ': run ' + entry.label + ' holds no rows to replay']); continue; }
      data.push([d, entry]);
    }
    if (!data.length) {
      showProblems(['nothing to replay in ' + m.source]);
      return false;
    }
    mark('loaded');
    R.runs = data.map(([d, entry], k) => prepareRun(d, entry, k));
    mark('prepared');
    R.duration = Math.max(...R.runs.map((r) => r.end - r.shift));
    $('bar').hidden = $('main').hidden = $('timeline').hidden = false;
    const kindText = R.runs.length > 1 ? R.runs.length + ' runs, one clock aligned on the failure' : 'run';
    $('title').textContent = (R.runs[0].d.scene.title || R.runs[0].d.figures.scenario || m.source) + ' \u2014 ' + kindText;
    document.title = 'Raven view: ' + $('title').textContent;
    if (m.back) { const a = $('back'); a.hidden = false; a.href = m.back.href; a.textContent = '\u2190 ' + m.back.label; }

    renderer = makeRenderer();
    camera = new THREE.PerspectiveCamera(50, 1, 0.05, 100);
    R.three = { renderer, scenes, get camera() { return camera; } };
    controls = new THREE.OrbitControls(camera, renderer.domElement);
    controls.addEventListener('change', () => { dirty = true; });
    for (const run of R.runs) {
      const scene = new THREE.Scene();
      buildRoom(scene, run.d.scene);
      scenes.push(scene);
      buildFleet(run);
      buildMarks(run);
    }
    if (R.runs.length > 1) {
      $('g-mode').hidden = false;
      $('mode').addEventListener('change', () => { overlay = $('mode').value === 'overlay'; placeRunObjects(); updatePoses(); setCamera(cameraMode); });
    }
    placeRunObjects();
    mark('built');
    const cam = $('camera');
    const opts = [['free', 'free (drag to orbit)'], ['birdseye', 'birds-eye'], ['perspective', 'perspective']]
      .concat(R.runs[0].vehicles.map((v) => ['follow:' + v.name, 'follow ' + v.name]));
    cam.innerHTML = opts.map(([v, t]) => '<option value="' + esc(v) + '">' + esc(t) + '</option>').join('');
    cam.addEventListener('change', () => setCamera(cam.value));
    const fr = $('focus-run');
    fr.innerHTML = R.runs.map((r, k) => '<option value="' + k + '">' + esc(r.label) + '</option>').join('');
    if (R.runs.length < 2) fr.hidden = true;
    const fillVehicles = () => {
      $('focus-vehicle').innerHTML = focusRun().vehicles.map((v, i) => '<option value="' + i + '">' + esc(v.name) + '</option>').join('');
      // The failed vehicle first, when there is one.
      const failed = focusRun().events.find((e) => e.kind === 'failure');
      const idx = failed ? focusRun().vehicles.findIndex((v) => v.name === failed.vehicle) : 0;
      $('focus-vehicle').value = String(Math.max(0, idx));
    };
    fillVehicles();
    fr.addEventListener('change', () => { fillVehicles(); buildPlots(); });
    $('focus-vehicle').addEventListener('change', buildPlots);
    for (const id of ['trails', 'propwash', 'commands']) $(id).addEventListener('change', updatePoses);
    if (!R.runs.some((r) => r.d.propwash && r.d.propwash.enabled)) $('propwash').parentNode.hidden = true;
    buildTable(m.table, m.runs.map((e) => e.label));
    mark('tabled');
    buildTimeline();
    mark('timeline');
    setCamera('free');
    mark('camera');
    window.addEventListener('resize', () => { dirty = true; drawPlots(); });
    buildPlots();
    mark('plotted');
    setTime(0);
    render();
    mark('drawn');
    requestAnimationFrame(loop);
    // Ready when the first frame is on the screen: two animation frames on
    // (the browser's GPU side may still be working when the calls return).
    await new Promise((resolve) => requestAnimationFrame(() => requestAnimationFrame(resolve)));
    mark('shown');
    return true;
  }

  // ------------------------------------------------------------ sweep page

  function initSweep(m) {
    const sw = m.sweep;
    R.sweep = sw;
    $('bar').hidden = false;
    for (const id of ['g-camera', 'g-focus', 'g-toggles']) $(id).hidden = true;
    $('title').textContent = 'sweep of ' + (sw.world || m.source) + ' \u2014 ' + sw.points.length + ' missions; click a point to replay it';
    document.title = 'Raven view: ' + $('title').textContent;
    $('sweep').hidden = false;
    // Panels: a severity (loss) and set value each; rings: the loop pairs.
    const key = (p) => [p.loss].concat(sw.sets.map((s) => p.set[s.slice(4)])).join(' | ');
    const panels = [], combos = [];
    for (const p of sw.points) {
      if (!panels.includes(key(p))) panels.push(key(p));
      if (!combos.includes(p.combo)) combos.push(p.combo);
    }
    const svg = $('map');
    const W = svg.clientWidth || 900, H = svg.clientHeight || 600;
    const cols = Math.min(panels.length, 3), rows = Math.ceil(panels.length / cols);
    const size = Math.min(W / cols, H / rows);
    const NS = 'http://www.w3.org/2000/svg';
    const el = (name, attrs, text) => {
      const e = document.createElementNS(NS, name);
      for (const k in attrs) e.setAttribute(k, attrs[k]);
      if (text !== undefined) e.textContent = text;
      svg.appendChild(e);
      return e;
    };
    svg.setAttribute('viewBox', '0 0 ' + W + ' ' + H);
    panels.forEach((panel, pi) => {
      const cx = (pi % cols + 0.5) * (W / cols), cy = (Math.floor(pi / cols) + 0.5) * (H / rows);
      const rmax = 0.40 * size, rmin = 0.12 * size;
      const ringR = (c) => combos.length > 1 ? rmin + (rmax - rmin) * c / (combos.length - 1) : 0.5 * (rmin + rmax);
      el('text', { x: cx, y: cy - rmax - 32, 'text-anchor': 'middle', 'font-weight': 'bold' },
        (panel.split(' | ')[0] ? 'loss ' + panel.split(' | ')[0] : 'the scenario\'s loss') + (sw.sets.length ? '  ' + sw.sets.map((s, i) => s.slice(4) + ' = ' + panel.split(' | ')[i + 1]).join(', ') : ''));
      combos.forEach((c, ci) => el('circle', { cx, cy, r: ringR(ci), fill: 'none', stroke: '#cccccc' }));
      el('text', { x: cx, y: cy + rmax + 34, 'text-anchor': 'middle', 'font-size': 11, fill: '#444' },
        'rings, inner to outer: ' + combos.map((c) => c || 'the scenario\'s loops').join(', '));
      el('circle', { cx, cy, r: 0.03 * size, fill: '#dcbd80', stroke: '#8a6d3b' });
      for (const [a, label] of [[0, '0'], [Math.PI / 2, '\u03c0/2'], [Math.PI, '\u00b1\u03c0'], [-Math.PI / 2, '\u2212\u03c0/2']])
        el('text', { x: cx + (rmax + 12) * Math.cos(a), y: cy - (rmax + 12) * Math.sin(a) + 4, 'text-anchor': 'middle', 'font-size': 10, fill: '#666' }, label);
      for (const p of sw.points.filter((q) => key(q) === panel)) {
        const r = ringR(combos.indexOf(p.combo)) + 5 * p.seed_rep;
        const [colour] = OUTCOME[p.outcome] || OUTCOME.error;
        const dot = el('circle', {
          class: 'pt' + (p.replay ? ' flown' : ''), cx: cx + r * Math.cos(p.theta), cy: cy - r * Math.sin(p.theta), r: 6, fill: colour,
          'data-index': p.index,
        });
        dot.addEventListener('mousemove', (e) => tip(e, p));
        dot.addEventListener('mouseleave', () => { $('tip').hidden = true; });
        dot.addEventListener('click', () => flyPoint(p));
      }
    });
    const legend = $('legend');
    legend.innerHTML = '<h3>outcome</h3>' + Object.keys(OUTCOME).filter((k) => sw.points.some((p) => p.outcome === k))
      .map((k) => '<div><span style="background:' + OUTCOME[k][0] + '"></span>' + esc(OUTCOME[k][1]) + '</div>').join('') +
      '<p>Angle: \u03b8_fail, the failed vehicle\'s phase on the circle; ring: the inner/outer loop pair. A thick outline: flown before, its replay opens at once.</p>';
    $('point-info').textContent = 'Hover a point for its figures; click it to replay the mission.';
  }

  function describe(p) {
    const mm = (x) => (x === null ? 'absent' : (x / 1000).toFixed(3) + ' m');
    return 'mission ' + p.index + '\n\u03b8_fail = ' + p.theta.toFixed(3) + ' rad, loss ' + (p.loss || 'the scenario\'s') +
      (p.combo ? ', ' + p.combo : '') + '\noutcome: ' + (OUTCOME[p.outcome] || [0, p.outcome])[1] +
      '\nd_min = ' + mm(p.d_min) + '\ndeparture radius = ' + mm(p.departure) + '\ncollisions: ' + p.collisions +
      (Object.keys(p.set).length ? '\n' + Object.entries(p.set).map(([k, v]) => k + ' = ' + v).join(', ') : '');
  }
  function tip(e, p) {
    const t = $('tip');
    t.hidden = false;
    t.textContent = describe(p);
    const wrap = $('map-wrap').getBoundingClientRect();
    t.style.left = (e.clientX - wrap.left + 12) + 'px';
    t.style.top = (e.clientY - wrap.top + 12) + 'px';
  }

  // A point's replay: open it when it was flown before; else, served, have
  // the server fly it (raven run --sweep-point); else say how to.
  async function flyPoint(p) {
    const info = $('point-info');
    if (p.replay) { window.location.href = p.replay; return; }
    if (location.protocol === 'http:') {
      info.textContent = 'Flying mission ' + p.index + ' (raven run --sweep-point) \u2026';
      R.flying = p.index;
      try {
        const res = await fetch('/api/fly?index=' + p.index);
        const j = await res.json();
        if (!res.ok || !j.replay) throw new Error(j.error || 'HTTP ' + res.status);
        window.location.href = j.replay;
      } catch (e) {
        info.textContent = 'Mission ' + p.index + ' could not be flown: ' + e.message;
        R.flying = null;
      }
      return;
    }
    info.textContent = describe(p) + '\n\nNot flown yet. Fly it with\n  raven run --sweep-point ' + R.sweep.dir + ' ' + p.index +
      '\nand write this page again (raven view), or open the page with\n  raven view ' + R.sweep.dir + ' --serve\nwhere a click flies it.';
  }

  // ------------------------------------------------------------ start

  async function main() {
    $('boot').hidden = true;
    const missing = window.RAVEN_LOAD_ERRORS.slice();
    if (missing.length) showProblems(missing.map((f) => f + ' did not load: the page\'s folder is incomplete; write it again with raven view DIR'));
    const m = window.RAVEN_DATA.manifest;
    if (!m) { R.ready = true; return; }
    R.kind = m.kind;
    showProblems(m.problems || []);
    if (typeof THREE === 'undefined' || !THREE.OrbitControls) { R.ready = true; return; }
    if (m.kind === 'sweep' && m.sweep) initSweep(m);
    else if (m.kind === 'run' || m.kind === 'compare') await initRuns(m);
    R.ready = true;
  }
  main().catch((e) => { showProblems(['the page failed: ' + e.message]); R.errors.push(String(e.stack || e)); R.ready = true; });
})();
