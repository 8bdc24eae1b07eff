// The ankle viewer and landmark picker: draws what the page's JSON holds with plain WebGL 1
// (no library, no network). Everything is computed by the model; this script only draws.
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("scene-data").textContent);
  const canvas = document.getElementById("gl");
  const statusEl = document.getElementById("status");
  const tip = document.getElementById("tip");
  const opts = {};
  location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
    if (kv) { const p = kv.split("="); opts[p[0]] = p.length > 1 ? decodeURIComponent(p[1]) : "1"; }
  });
  const gl = canvas.getContext("webgl", { preserveDrawingBuffer: true, antialias: true });
  if (!gl) {
    statusEl.textContent = JSON.stringify({ ok: false, error: "WebGL is not available" });
    document.body.insertAdjacentHTML("beforeend", "<p style='padding:2em'>This browser has no WebGL.</p>");
    return;
  }

  // ---------------------------------------------------------------- 4x4 matrices (column-major)
  function mul(a, b) {
    const o = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      let s = 0; for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
      o[c * 4 + r] = s;
    }
    return o;
  }
  function perspective(fovy, aspect, near, far) {
    const f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
    o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1; o[14] = 2 * far * near / (near - far);
    return o;
  }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function norm(a) { const n = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / n, a[1] / n, a[2] / n]; }
  function lookAt(eye, target, up) {
    const f = norm(sub(target, eye)), s = norm(cross(f, up)), u = cross(s, f);
    return new Float32Array([s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0,
      -dot(s, eye), -dot(u, eye), dot(f, eye), 1]);
  }
  const IDENTITY = new Float32Array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
  // A body placement: row-major [R | t] (t in the page's units) → column-major 4x4.
  function placement(p) {
    return new Float32Array([p[0], p[4], p[8], 0, p[1], p[5], p[9], 0, p[2], p[6], p[10], 0, p[3], p[7], p[11], 1]);
  }
  function normalMatrix(m) { return new Float32Array([m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]]); }

  // ---------------------------------------------------------------- shaders
  function shader(type, src) {
    const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
    return s;
  }
  const prog = gl.createProgram();
  gl.attachShader(prog, shader(gl.VERTEX_SHADER,
    "attribute vec3 aPos; attribute vec3 aNrm; uniform mat4 uVP; uniform mat4 uModel; uniform mat3 uNrm;" +
    "varying vec3 vN; void main() { vN = uNrm * aNrm; gl_Position = uVP * uModel * vec4(aPos, 1.0); }"));
  gl.attachShader(prog, shader(gl.FRAGMENT_SHADER,
    "precision mediump float; varying vec3 vN; uniform vec4 uColor; uniform vec3 uLight;" +
    "void main() { float d = abs(dot(normalize(vN), uLight)); gl_FragColor = vec4(uColor.rgb * (0.38 + 0.62 * d), uColor.a); }"));
  gl.linkProgram(prog);
  if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(prog));
  gl.useProgram(prog);
  const loc = {
    pos: gl.getAttribLocation(prog, "aPos"), nrm: gl.getAttribLocation(prog, "aNrm"),
    vp: gl.getUniformLocation(prog, "uVP"), model: gl.getUniformLocation(prog, "uModel"),
    nrmM: gl.getUniformLocation(prog, "uNrm"), color: gl.getUniformLocation(prog, "uColor"),
    light: gl.getUniformLocation(prog, "uLight"),
  };
  gl.enable(gl.DEPTH_TEST);
  gl.enableVertexAttribArray(loc.pos); gl.enableVertexAttribArray(loc.nrm);

  // Interleaved position + normal triangles in one buffer.
  function upload(buf, arr, dynamic) {
    gl.bindBuffer(gl.ARRAY_BUFFER, buf);
    gl.bufferData(gl.ARRAY_BUFFER, arr, dynamic ? gl.DYNAMIC_DRAW : gl.STATIC_DRAW);
  }
  function drawBuffer(buf, first, count, model, color) {
    gl.bindBuffer(gl.ARRAY_BUFFER, buf);
    gl.vertexAttribPointer(loc.pos, 3, gl.FLOAT, false, 24, 0);
    gl.vertexAttribPointer(loc.nrm, 3, gl.FLOAT, false, 24, 12);
    gl.uniformMatrix4fv(loc.model, false, model);
    gl.uniformMatrix3fv(loc.nrmM, false, normalMatrix(model));
    gl.uniform4fv(loc.color, color);
    gl.drawArrays(gl.TRIANGLES, first, count);
  }

  // ---------------------------------------------------------------- meshes (flat shaded)
  const meshes = data.meshes.map(function (m) {
    const v = m.vertices, t = m.triangles, out = new Float32Array(t.length * 6);
    for (let i = 0; i < t.length; i += 3) {
      const a = [v[3 * t[i]], v[3 * t[i] + 1], v[3 * t[i] + 2]];
      const b = [v[3 * t[i + 1]], v[3 * t[i + 1] + 1], v[3 * t[i + 1] + 2]];
      const c = [v[3 * t[i + 2]], v[3 * t[i + 2] + 1], v[3 * t[i + 2] + 2]];
      const n = norm(cross(sub(b, a), sub(c, a)));
      [a, b, c].forEach(function (p, k) { out.set(p, (i + k) * 6); out.set(n, (i + k) * 6 + 3); });
    }
    const buf = gl.createBuffer(); upload(buf, out, false);
    return { name: m.name, frame: m.frame, buf: buf, count: t.length, v: v, t: t, visible: true };
  });

  // A tube (8-sided prism) from a to b: 48 vertices of position + normal.
  const SIDES = 8;
  function tube(out, at, a, b, r) {
    const d = sub(b, a), len = Math.hypot(d[0], d[1], d[2]);
    if (len < 1e-9) return at;
    const w = scale(d, 1 / len), h = Math.abs(w[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
    const u = norm(cross(w, h)), v = cross(w, u);
    for (let k = 0; k < SIDES; k++) {
      const a0 = 2 * Math.PI * k / SIDES, a1 = 2 * Math.PI * (k + 1) / SIDES;
      const n0 = add(scale(u, Math.cos(a0)), scale(v, Math.sin(a0))), n1 = add(scale(u, Math.cos(a1)), scale(v, Math.sin(a1)));
      const p00 = add(a, scale(n0, r)), p01 = add(a, scale(n1, r)), p10 = add(b, scale(n0, r)), p11 = add(b, scale(n1, r));
      [[p00, n0], [p10, n0], [p11, n1], [p00, n0], [p11, n1], [p01, n1]].forEach(function (q) {
        out.set(q[0], at); out.set(q[1], at + 3); at += 6;
      });
    }
    return at;
  }
  // A small sphere (markers): latitude-longitude triangles.
  function sphere(out, at, c, r) {
    const N = 8, M = 6;
    function pt(i, j) { const th = Math.PI * j / M, ph = 2 * Math.PI * i / N;
      return [Math.sin(th) * Math.cos(ph), Math.sin(th) * Math.sin(ph), Math.cos(th)]; }
    for (let i = 0; i < N; i++) for (let j = 0; j < M; j++) {
      const q = [pt(i, j), pt(i + 1, j), pt(i + 1, j + 1), pt(i, j), pt(i + 1, j + 1), pt(i, j + 1)];
      q.forEach(function (n) { out.set(add(c, scale(n, r)), at); out.set(n, at + 3); at += 6; });
    }
    return at;
  }
  const SPHERE_FLOATS = 8 * 6 * 6 * 6;

  // ---------------------------------------------------------------- camera
  let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  function grow(p) { for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); } }
  meshes.forEach(function (m) { for (let i = 0; i < m.v.length; i += 3) grow([m.v[i], m.v[i + 1], m.v[i + 2]]); });
  (data.frames || []).slice(0, 1).forEach(function (f) {
    f.points.forEach(function (p) { for (let i = 0; i < p.length; i += 3) grow([p[i], p[i + 1], p[i + 2]]); });
  });
  if (!isFinite(lo[0])) { lo = [-1, -1, -1]; hi = [1, 1, 1]; }
  const extent = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) || 1;
  const FOV = 40 * Math.PI / 180;
  const left = data.side === "left";
  // The viewer looks at the ankle (the ligaments' centroid, 300 mm across); the picker at all.
  let target = scale(add(lo, hi), 0.5), across = extent;
  if (data.mode === "view") {
    let c = [0, 0, 0], n = 0;
    data.frames[0].points.forEach(function (p, e) {
      if (data.elements[e].kind !== "ligament") return;
      for (let i = 0; i < p.length; i += 3) { c = add(c, [p[i], p[i + 1], p[i + 2]]); n++; }
    });
    if (n) { target = scale(c, 1 / n); across = Math.min(extent, 300); }
  }
  const cam = { target: target, dist: 0.6 * across / Math.tan(FOV / 2), az: left ? 2.4 : 0.75, el: 0.25 };
  function eye() {
    return add(cam.target, scale([Math.cos(cam.el) * Math.cos(cam.az), Math.cos(cam.el) * Math.sin(cam.az), Math.sin(cam.el)], cam.dist));
  }
  function matrices() {
    const w = canvas.clientWidth || 1, h = canvas.clientHeight || 1, e = eye();
    const up = Math.abs(Math.cos(cam.el)) < 1e-6 ? [0, 1, 0] : [0, 0, 1];
    return { vp: mul(perspective(FOV, w / h, cam.dist / 100, cam.dist * 10), lookAt(e, cam.target, up)), w: w, h: h, eye: e, up: up };
  }
  function project(vp, p, w, h) {
    const x = vp[0] * p[0] + vp[4] * p[1] + vp[8] * p[2] + vp[12], y = vp[1] * p[0] + vp[5] * p[1] + vp[9] * p[2] + vp[13];
    const ww = vp[3] * p[0] + vp[7] * p[1] + vp[11] * p[2] + vp[15];
    if (ww <= 0) return null;
    return [(x / ww + 1) * w / 2, (1 - y / ww) * h / 2];
  }

  // ---------------------------------------------------------------- colours
  const STOPS = [[0.0, [0.19, 0.21, 0.58]], [0.25, [0.27, 0.46, 0.71]], [0.5, [0.99, 0.87, 0.55]],
    [0.75, [0.96, 0.43, 0.26]], [1.0, [0.65, 0.0, 0.15]]];
  function colormap(x) {
    x = Math.max(0, Math.min(1, x));
    for (let i = 1; i < STOPS.length; i++) if (x <= STOPS[i][0]) {
      const a = STOPS[i - 1], b = STOPS[i], s = (x - a[0]) / (b[0] - a[0]);
      return [0, 1, 2].map(function (k) { return a[1][k] + s * (b[1][k] - a[1][k]); });
    }
    return STOPS[STOPS.length - 1][1];
  }
  const BONE = [0.89, 0.85, 0.76, 1], ANKLE_AXIS = [0.1, 0.3, 0.95, 1], SUBTALAR_AXIS = [0.0, 0.62, 0.3, 1];
  const NEUTRAL_ELEMENT = { ligament: [0.35, 0.35, 0.42, 1], muscle: [0.62, 0.25, 0.25, 1] };
  function elementColor(e, f) {
    const el = data.elements[e];
    if (!data.force_range || !f.forces.length) return NEUTRAL_ELEMENT[el.kind];
    return colormap(f.forces[e] / data.force_range[el.kind]).concat([1]);
  }

  // ---------------------------------------------------------------- state and drawing
  const view = data.mode === "view";
  const nFrames = view ? data.frames.length : 1;
  let frame = Math.max(0, Math.min(nFrames - 1, parseInt(opts.frame || "0", 10) || 0));
  if (opts.bones === "0") meshes.forEach(function (m) { m.visible = false; });
  const dynBuf = gl.createBuffer();
  let segments = []; // [element, a, b] of the current frame, for hover
  let only = null; // draw this element alone (no axes), for checks of the picture
  const errors = [];

  function bodyMatrix(name, f) {
    if (!view || name === "tibia") return IDENTITY;
    return placement(f[name]);
  }

  function draw() {
    const dpr = window.devicePixelRatio || 1, cw = canvas.clientWidth, ch = canvas.clientHeight;
    if (canvas.width !== Math.round(cw * dpr) || canvas.height !== Math.round(ch * dpr)) {
      canvas.width = Math.round(cw * dpr); canvas.height = Math.round(ch * dpr);
    }
    gl.viewport(0, 0, canvas.width, canvas.height);
    gl.clearColor(1, 1, 1, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    const m = matrices();
    gl.uniformMatrix4fv(loc.vp, false, m.vp);
    gl.uniform3fv(loc.light, norm(sub(m.eye, cam.target)));
    const f = view ? data.frames[frame] : null;
    meshes.forEach(function (mesh) {
      if (mesh.visible) drawBuffer(mesh.buf, 0, mesh.count, bodyMatrix(mesh.frame, f), BONE);
    });
    if (view) drawElements(f); else drawMarkers();
    writeStatus(m);
  }

  function drawElements(f) {
    segments = [];
    let total = 0;
    f.points.forEach(function (p) { total += Math.max(0, p.length / 3 - 1); });
    const out = new Float32Array((total + 2) * SIDES * 36);
    let at = 0; const ranges = [];
    f.points.forEach(function (p, e) {
      const start = at, r = data.elements[e].kind === "ligament" ? 0.9 : 1.3;
      for (let i = 0; i + 5 < p.length; i += 3) {
        const a = [p[i], p[i + 1], p[i + 2]], b = [p[i + 3], p[i + 4], p[i + 5]];
        at = tube(out, at, a, b, r); segments.push([e, a, b]);
      }
      ranges.push([start / 6, (at - start) / 6, elementColor(e, f)]);
    });
    const half = 70, ao = data.ankle_axis.origin, aa = data.ankle_axis.axis;
    const s0 = at; at = tube(out, at, add(ao, scale(aa, -half)), add(ao, scale(aa, half)), 0.6);
    const s1 = at; at = tube(out, at, add(f.subtalar_origin, scale(f.subtalar_axis, -half)), add(f.subtalar_origin, scale(f.subtalar_axis, half)), 0.6);
    upload(dynBuf, out.subarray(0, at), true);
    ranges.forEach(function (r, e) { if (only === null || only === e) drawBuffer(dynBuf, r[0], r[1], IDENTITY, r[2]); });
    if (only !== null) return;
    drawBuffer(dynBuf, s0 / 6, (s1 - s0) / 6, IDENTITY, ANKLE_AXIS);
    drawBuffer(dynBuf, s1 / 6, (at - s1) / 6, IDENTITY, SUBTALAR_AXIS);
  }

  // ---------------------------------------------------------------- picker state
  const picks = {}; // name → {position, mesh, source, description}
  let current = null;
  if (!view) {
    Object.keys(data.initial).forEach(function (k) { picks[k] = data.initial[k]; });
    current = (data.needed.find(function (n) { return !picks[n.name]; }) || data.needed[0] || {}).name || null;
  }
  function drawMarkers() {
    const names = Object.keys(picks).filter(function (k) { return data.needed.some(function (n) { return n.name === k; }); });
    if (!names.length) return;
    const out = new Float32Array(names.length * SPHERE_FLOATS);
    let at = 0; const r = extent * 0.004;
    names.forEach(function (k) { at = sphere(out, at, picks[k].position, k === current ? 1.6 * r : r); });
    upload(dynBuf, out, true);
    names.forEach(function (k, i) {
      drawBuffer(dynBuf, i * SPHERE_FLOATS / 6, SPHERE_FLOATS / 6, IDENTITY, k === current ? [0.9, 0.1, 0.1, 1] : [0.75, 0.1, 0.75, 1]);
    });
  }

  // ---------------------------------------------------------------- status (read by tests)
  function drawnElements(m) {
    if (!view) return 0;
    const seen = {};
    segments.forEach(function (s) {
      const a = project(m.vp, s[1], m.w, m.h), b = project(m.vp, s[2], m.w, m.h);
      const inside = function (p) { return p && p[0] >= 0 && p[0] <= m.w && p[1] >= 0 && p[1] <= m.h; };
      if (inside(a) || inside(b)) seen[s[0]] = true;
    });
    return Object.keys(seen).length;
  }
  function writeStatus(m) {
    statusEl.textContent = JSON.stringify({
      ok: errors.length === 0, mode: data.mode, elements: view ? data.elements.length : 0,
      drawn: drawnElements(m), frame: frame, frames: nFrames, meshes: meshes.length, errors: errors,
    });
  }
  window.addEventListener("error", function (e) { errors.push(String(e.message)); });

  // ---------------------------------------------------------------- hover and picking
  function distToSegment(p, a, b) {
    const d = [b[0] - a[0], b[1] - a[1]], l2 = d[0] * d[0] + d[1] * d[1];
    const t = l2 > 0 ? Math.max(0, Math.min(1, ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2)) : 0;
    return Math.hypot(p[0] - a[0] - t * d[0], p[1] - a[1] - t * d[1]);
  }
  function hover(x, y) {
    const m = matrices(); let best = null, bestD = 8;
    segments.forEach(function (s) {
      const a = project(m.vp, s[1], m.w, m.h), b = project(m.vp, s[2], m.w, m.h);
      if (!a || !b) return;
      const d = distToSegment([x, y], a, b);
      if (d < bestD) { bestD = d; best = s[0]; }
    });
    if (best === null) { tip.style.display = "none"; return; }
    const el = data.elements[best], f = data.frames[frame];
    const force = f.forces.length ? f.forces[best].toFixed(1) + " N" : "no tension data (neutral pose)";
    tip.textContent = el.name + " (" + el.full_name + ", " + el.kind + "): " + force;
    tip.style.left = (x + 12) + "px"; tip.style.top = (y + 12) + "px"; tip.style.display = "block";
  }
  // The ray through a pixel, in world coordinates.
  function ray(x, y) {
    const m = matrices(), f = norm(sub(cam.target, m.eye)), s = norm(cross(f, m.up)), u = cross(s, f);
    const t = Math.tan(FOV / 2), nx = 2 * x / m.w - 1, ny = 1 - 2 * y / m.h;
    return { o: m.eye, d: norm(add(f, add(scale(s, nx * t * m.w / m.h), scale(u, ny * t)))) };
  }
  function intersect(r) {
    let best = null;
    meshes.forEach(function (mesh) {
      if (!mesh.visible) return;
      const v = mesh.v, t = mesh.t;
      for (let i = 0; i < t.length; i += 3) {
        const ia = 3 * t[i], ib = 3 * t[i + 1], ic = 3 * t[i + 2];
        const a = [v[ia], v[ia + 1], v[ia + 2]], e1 = [v[ib] - a[0], v[ib + 1] - a[1], v[ib + 2] - a[2]];
        const e2 = [v[ic] - a[0], v[ic + 1] - a[1], v[ic + 2] - a[2]];
        const p = cross(r.d, e2), det = dot(e1, p);
        if (Math.abs(det) < 1e-18) continue;
        const inv = 1 / det, s = sub(r.o, a), u = dot(s, p) * inv;
        if (u < -1e-7 || u > 1 + 1e-7) continue;
        const q = cross(s, e1), w = dot(r.d, q) * inv;
        if (w < -1e-7 || u + w > 1 + 1e-7) continue;
        const dist = dot(e2, q) * inv;
        if (dist > 0 && (!best || dist < best.dist)) best = { dist: dist, mesh: mesh, tri: [t[i], t[i + 1], t[i + 2]] };
      }
    });
    if (!best) return null;
    let point = add(r.o, scale(r.d, best.dist));
    if (snapBox && snapBox.checked) {
      let dmin = Infinity;
      best.tri.forEach(function (k) {
        const q = [best.mesh.v[3 * k], best.mesh.v[3 * k + 1], best.mesh.v[3 * k + 2]], d = Math.hypot.apply(null, sub(q, point));
        if (d < dmin) { dmin = d; point = q; }
      });
    }
    return { point: point, mesh: best.mesh.name };
  }
  function pickAt(x, y) {
    if (!current) return;
    const hit = intersect(ray(x, y));
    if (!hit) return;
    const need = data.needed.find(function (n) { return n.name === current; }) || {};
    picks[current] = { position: hit.point, mesh: hit.mesh, source: "picked on " + hit.mesh + " in ankle model pick", description: need.description };
    const next = data.needed.find(function (n) { return !picks[n.name]; });
    current = next ? next.name : current;
    renderSide(); draw();
  }

  // ---------------------------------------------------------------- mouse
  let drag = null;
  canvas.addEventListener("mousedown", function (e) { drag = { x: e.clientX, y: e.clientY, x0: e.clientX, y0: e.clientY, b: e.button, shift: e.shiftKey }; });
  window.addEventListener("mouseup", function (e) {
    if (drag && Math.hypot(e.clientX - drag.x0, e.clientY - drag.y0) < 4 && drag.b === 0 && !view) pickAt(e.clientX, e.clientY);
    drag = null;
  });
  canvas.addEventListener("mousemove", function (e) {
    if (drag) {
      const dx = e.clientX - drag.x, dy = e.clientY - drag.y; drag.x = e.clientX; drag.y = e.clientY;
      if (drag.b === 2 || drag.shift) {
        const m = matrices(), f = norm(sub(cam.target, m.eye)), s = norm(cross(f, m.up)), u = cross(s, f);
        const k = cam.dist * 2 * Math.tan(FOV / 2) / m.h;
        cam.target = add(cam.target, add(scale(s, -dx * k), scale(u, dy * k)));
      } else {
        cam.az -= dx * 0.01; cam.el = Math.max(-1.55, Math.min(1.55, cam.el + dy * 0.01));
      }
      draw();
    } else if (view) hover(e.clientX, e.clientY);
  });
  canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
  canvas.addEventListener("wheel", function (e) { e.preventDefault(); cam.dist *= Math.exp(e.deltaY * 0.001); draw(); }, { passive: false });
  window.addEventListener("resize", draw);

  // ---------------------------------------------------------------- panels
  const panel = document.getElementById("panel"), legend = document.getElementById("legend");
  let snapBox = null, playing = false, slider = null, label = null;
  function frameLabel() {
    const f = data.frames[frame];
    label.textContent = "t = " + f.t.toFixed(3) + " s   ankle " + f.qa_deg.toFixed(1) + "°, subtalar " + f.qs_deg.toFixed(1) + "°";
  }
  function setFrame(k) { frame = Math.max(0, Math.min(nFrames - 1, k)); if (slider) slider.value = frame; if (label) frameLabel(); draw(); }
  if (view) {
    legend.innerHTML = "<b></b><br><span style='color:#1a4df2'>&#9644;</span> ankle axis &nbsp; <span style='color:#009e4d'>&#9644;</span> subtalar axis";
    legend.firstChild.textContent = data.title;
    const play = document.createElement("button"); play.id = "play"; play.textContent = "▶ play";
    slider = document.createElement("input"); slider.type = "range"; slider.id = "slider"; slider.min = 0; slider.max = nFrames - 1; slider.value = frame;
    label = document.createElement("span"); label.id = "time";
    panel.append(play, slider, label);
    if (nFrames < 2) { play.style.display = "none"; slider.style.display = "none"; }
    frameLabel();
    if (!data.force_range) legend.insertAdjacentHTML("beforeend", "<br>neutral pose (no result): elements are not coloured by tension");
    slider.addEventListener("input", function () { setFrame(parseInt(slider.value, 10)); });
    let t0 = 0, start = 0;
    function tick(now) {
      if (!playing) return;
      const t = data.frames[start].t + (now - t0) / 1000;
      let k = frame; while (k + 1 < nFrames && data.frames[k + 1].t <= t) k++;
      setFrame(k);
      if (k >= nFrames - 1) { playing = false; play.textContent = "▶ play"; return; }
      requestAnimationFrame(tick);
    }
    play.addEventListener("click", function () {
      playing = !playing; play.textContent = playing ? "❚❚ pause" : "▶ play";
      if (playing) { if (frame >= nFrames - 1) setFrame(0); start = frame; t0 = performance.now(); requestAnimationFrame(tick); }
    });
    drawColorBars();
  } else {
    setupPicker();
  }

  function drawColorBars() {
    const bar = document.getElementById("bar"), c = bar.getContext("2d");
    c.clearRect(0, 0, bar.width, bar.height);
    if (!data.force_range) { bar.style.display = "none"; return; }
    [["ligament", "ligaments"], ["muscle", "muscles"]].forEach(function (k, i) {
      const x = 10 + i * 72, y0 = 24, h = 200, max = data.force_range[k[0]];
      c.fillStyle = "#222"; c.font = "12px sans-serif"; c.fillText(k[1] + ", N", x - 4, 14);
      for (let j = 0; j < h; j++) {
        const col = colormap(1 - j / h);
        c.fillStyle = "rgb(" + col.map(function (v) { return Math.round(v * 255); }).join(",") + ")";
        c.fillRect(x, y0 + j, 14, 1);
      }
      c.fillStyle = "#222";
      for (let q = 0; q <= 4; q++) {
        const y = y0 + h - q * h / 4;
        c.fillRect(x + 14, y, 4, 1);
        c.fillText((max * q / 4).toFixed(max >= 100 ? 0 : 1), x + 20, y + 4);
      }
    });
  }

  // ---------------------------------------------------------------- picker panel
  function setupPicker() {
    const side = document.getElementById("side");
    side.style.display = "block";
    legend.textContent = data.title + ": select a landmark, click it on the bone (drag to turn, shift-drag to pan, wheel to zoom)";
    snapBox = document.createElement("input"); snapBox.type = "checkbox"; snapBox.id = "snap"; snapBox.checked = opts.snap === "1";
    const snapLabel = document.createElement("label"); snapLabel.append(snapBox, " snap to the nearest vertex");
    const redo = document.createElement("button"); redo.id = "redo"; redo.textContent = "redo current";
    redo.addEventListener("click", function () { if (current) { delete picks[current]; renderSide(); draw(); } });
    const dl = document.createElement("button"); dl.id = "download"; dl.textContent = "download landmarks.json";
    dl.addEventListener("click", download);
    panel.append(snapLabel, redo, dl);
    meshes.forEach(function (m, i) {
      const b = document.createElement("input"); b.type = "checkbox"; b.checked = true; b.id = "mesh" + i;
      b.addEventListener("change", function () { m.visible = b.checked; draw(); });
      const l = document.createElement("label"); l.append(b, " " + m.name + " "); panel.append(l);
    });
    renderSide();
  }
  function renderSide() {
    const side = document.getElementById("side");
    if (view || !side) return;
    side.innerHTML = "";
    const done = data.needed.filter(function (n) { return picks[n.name]; }).length;
    const h = document.createElement("div"); h.textContent = done + " of " + data.needed.length + " landmarks placed"; side.append(h);
    let group = null, ul = null;
    data.needed.forEach(function (n) {
      if (n.group !== group) {
        group = n.group; const g = document.createElement("b"); g.textContent = group; side.append(g);
        ul = document.createElement("ul"); side.append(ul);
      }
      const li = document.createElement("li"); li.dataset.name = n.name;
      if (n.name === current) li.className = "current";
      const mark = document.createElement("span"); const p = picks[n.name];
      mark.className = p ? "done" : "todo"; mark.textContent = p ? (data.initial[n.name] === p ? "✓ (file) " : "✓ ") : "✗ ";
      li.append(mark, n.name);
      li.title = n.description || "";
      li.addEventListener("click", function () { current = n.name; renderSide(); draw(); });
      ul.append(li);
    });
  }
  function landmarksDocument() {
    const marks = {};
    data.needed.forEach(function (n) { if (picks[n.name]) marks[n.name] = clean(picks[n.name]); });
    Object.keys(picks).forEach(function (k) { if (!marks[k]) marks[k] = clean(picks[k]); });
    return { format: "ankle-landmarks", version: 1, description: "landmarks placed in ankle model pick",
      side: data.side, units: data.units, axes: data.axes, meshes: data.placements, landmarks: marks };
  }
  function clean(p) {
    const o = { position: p.position.slice(0, 3) };
    ["mesh", "source", "description"].forEach(function (k) { if (p[k] !== undefined && p[k] !== null) o[k] = p[k]; });
    return o;
  }
  function download() {
    const text = JSON.stringify(landmarksDocument(), null, 2) + "\n";
    const a = document.createElement("a");
    a.href = URL.createObjectURL(new Blob([text], { type: "application/json" }));
    a.download = "landmarks.json"; document.body.append(a); a.click(); a.remove();
  }

  // ---------------------------------------------------------------- the page's API (tests, scripting)
  window.ankleView = {
    setFrame: setFrame,
    frame: function () { return frame; },
    // Screen position (CSS pixels) of a point in world coordinates, or null behind the camera.
    screenOf: function (p) { const m = matrices(); return project(m.vp, p, m.w, m.h); },
    // Show only `mesh` and look at point p along the outward normal of the mesh vertex nearest it.
    lookAtPoint: function (p, meshName) {
      const mesh = meshes.find(function (m) { return m.name === meshName; });
      meshes.forEach(function (m) { m.visible = m === mesh; });
      let n = [0, 0, 1];
      if (mesh) {
        let k = 0, dmin = Infinity;
        for (let i = 0; i < mesh.v.length; i += 3) {
          const d = Math.hypot(mesh.v[i] - p[0], mesh.v[i + 1] - p[1], mesh.v[i + 2] - p[2]);
          if (d < dmin) { dmin = d; k = i / 3; }
        }
        let acc = [0, 0, 0];
        for (let i = 0; i < mesh.t.length; i += 3) if (mesh.t[i] === k || mesh.t[i + 1] === k || mesh.t[i + 2] === k) {
          const a = mesh.t[i], b = mesh.t[i + 1], c = mesh.t[i + 2], V = function (j) { return [mesh.v[3 * j], mesh.v[3 * j + 1], mesh.v[3 * j + 2]]; };
          acc = add(acc, cross(sub(V(b), V(a)), sub(V(c), V(a))));
        }
        n = norm(acc);
      }
      // From whichever side of the surface the point is seen first (the winding may be either).
      const aim = function (d) {
        cam.target = p.slice(0, 3); cam.el = Math.asin(Math.max(-0.99, Math.min(0.99, d[2]))); cam.az = Math.atan2(d[1], d[0]);
        cam.dist = extent * 0.03;
      };
      // Along the normal either way first, then other directions, until nothing is in front.
      const dirs = [n, scale(n, -1)];
      for (let i = -1; i <= 1; i++) for (let j = -1; j <= 1; j++) for (let k = -1; k <= 1; k++) {
        if (i || j || k) dirs.push(norm([i, j, k]));
      }
      for (const d of dirs) {
        aim(d);
        const m = matrices(), hit = intersect(ray(m.w / 2, m.h / 2));
        if (hit && Math.hypot.apply(null, sub(hit.point, p)) < 1e-6 * extent) break;
      }
      draw();
      return window.ankleView.screenOf(p);
    },
    // Draw element e alone (null: all), bones kept as they are.
    only: function (e) { only = e; draw(); },
    hideMeshes: function () { meshes.forEach(function (m) { m.visible = false; }); draw(); },
    showAllMeshes: function () { meshes.forEach(function (m) { m.visible = true; }); draw(); },
    // What a click at (x, y) would place: {point, mesh} or null.
    hitAt: function (x, y) { const h = intersect(ray(x, y)); return h && { point: h.point, mesh: h.mesh }; },
    camera: function () { return { target: cam.target, dist: cam.dist, az: cam.az, el: cam.el }; },
    select: function (name) { current = name; renderSide(); draw(); },
    current: function () { return current; },
    picked: function (name) { return picks[name] ? clean(picks[name]) : null; },
    landmarks: landmarksDocument,
    elementsDrawn: function () { return drawnElements(matrices()); },
  };
  draw();
})();
