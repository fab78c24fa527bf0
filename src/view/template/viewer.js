// crocus view: the page's player. Hand-written WebGL 1 (no dependency).
// The data (element #crocus-data) holds, per file, the world pose of each
// drawn body per sample ([x y z qx qy qz qw] each), the feet's positions,
// the contact forces (simulations) or planned phases (solutions), the
// impedance schedule and the terrain; this script interpolates between
// samples and draws. Written for crocus; see src/view/mod.rs.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const body = document.body;
  let failed = false;

  // ---- errors: shown in the page, never a blank canvas -------------------
  function fail(message) {
    if (failed) return;
    failed = true;
    const box = $("error");
    box.hidden = false;
    box.textContent = "";
    const h = document.createElement("h2");
    h.textContent = "crocus view cannot show this file";
    box.appendChild(h);
    box.appendChild(document.createTextNode(String(message)));
    $("controls").style.display = "none";
    $("phase").style.display = "none";
    $("plot").style.display = "none";
    $("help").style.display = "none";
    body.dataset.status = "error";
    document.title = "crocus view: error";
  }
  window.addEventListener("error", (e) => fail("the viewer failed: " + e.message));
  window.addEventListener("unhandledrejection", (e) => fail("the viewer failed: " + e.reason));

  // ---- the data ------------------------------------------------------------
  let data;
  try {
    data = JSON.parse($("crocus-data").textContent);
  } catch (e) {
    fail("the page's data is not valid JSON: " + e.message);
    return;
  }
  const problem = check(data);
  if (problem) {
    fail(problem);
    return;
  }

  /** Why `d` cannot be shown, or null. */
  function check(d) {
    if (typeof d !== "object" || d === null) return "the page's data is not an object";
    if (d.error) return d.error;
    if (d.version !== 1) return "the page's data has version " + d.version + "; this viewer reads version 1";
    if (!Array.isArray(d.runs) || d.runs.length < 1 || d.runs.length > 2)
      return "the page's data needs one or two runs (`runs`)";
    for (const [k, r] of d.runs.entries()) {
      const where = "runs[" + k + "]";
      if (!r || typeof r !== "object") return where + " is not an object";
      const nums = (a) => Array.isArray(a) && a.every((x) => typeof x === "number" && isFinite(x));
      if (!nums(r.t) || r.t.length < 1) return where + ".t: expected sample times";
      if (!r.robot || !Array.isArray(r.robot.bodies) || !Array.isArray(r.robot.feet))
        return where + ".robot: expected `bodies` and `feet`";
      const nb = r.robot.bodies.length, nf = r.robot.feet.length;
      for (const [name, rows, width] of [["poses", r.poses, 7 * nb], ["feet", r.feet, 3 * nf]]) {
        if (!Array.isArray(rows) || rows.length !== r.t.length)
          return where + "." + name + ": expected " + r.t.length + " samples";
        for (const [i, row] of rows.entries())
          if (!nums(row) || row.length !== width)
            return where + "." + name + "[" + i + "]: expected " + width + " finite numbers";
      }
      if (r.forces !== null) {
        if (!Array.isArray(r.forces) || r.forces.length !== r.t.length)
          return where + ".forces: expected null or " + r.t.length + " samples";
        for (const [i, row] of r.forces.entries())
          if (!nums(row) || row.length !== 3 * nf)
            return where + ".forces[" + i + "]: expected " + 3 * nf + " finite numbers";
        if (!r.plot || !nums(r.plot.t) || !Array.isArray(r.plot.fz) || r.plot.fz.length !== r.plot.t.length)
          return where + ".plot: expected the normal forces {t, fz} of the simulation";
      }
      if (r.gains !== null && (!r.gains || !nums(r.gains.t) || !nums(r.gains.kp) || !nums(r.gains.kd)))
        return where + ".gains: expected null or {t, kp, kd}";
      if (!Array.isArray(r.terrain) || r.terrain.length < 1) return where + ".terrain: expected the ground";
    }
    return null;
  }

  // ---- small linear algebra (column-major 4×4) -----------------------------
  const M4 = {
    mul(a, b) {
      const o = new Float32Array(16);
      for (let c = 0; c < 4; c++)
        for (let r = 0; r < 4; r++) {
          let s = 0;
          for (let k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
          o[c * 4 + r] = s;
        }
      return o;
    },
    perspective(fovy, aspect, near, far) {
      const f = 1 / Math.tan(fovy / 2), o = new Float32Array(16);
      o[0] = f / aspect; o[5] = f; o[10] = (far + near) / (near - far); o[11] = -1;
      o[14] = (2 * far * near) / (near - far);
      return o;
    },
    lookAt(eye, at, up) {
      const z = norm(sub(eye, at)), x = norm(cross(up, z)), y = cross(z, x), o = new Float32Array(16);
      o[0] = x[0]; o[4] = x[1]; o[8] = x[2]; o[12] = -dot(x, eye);
      o[1] = y[0]; o[5] = y[1]; o[9] = y[2]; o[13] = -dot(y, eye);
      o[2] = z[0]; o[6] = z[1]; o[10] = z[2]; o[14] = -dot(z, eye);
      o[15] = 1;
      return o;
    },
    /** Translation t, rotation quaternion q (x y z w), scale s (3). */
    pose(t, q, s) {
      const [x, y, z, w] = q, o = new Float32Array(16);
      const r = [
        1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w),
        2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
        2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y),
      ];
      for (let c = 0; c < 3; c++) for (let k = 0; k < 3; k++) o[c * 4 + k] = r[c * 3 + k] * s[c];
      o[12] = t[0]; o[13] = t[1]; o[14] = t[2]; o[15] = 1;
      return o;
    },
  };
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function norm(a) { const n = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / n, a[1] / n, a[2] / n]; }
  function qmul(a, b) {
    return [
      a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
      a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
      a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
      a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2],
    ];
  }
  function qrot(q, v) {
    const p = qmul(qmul(q, [v[0], v[1], v[2], 0]), [-q[0], -q[1], -q[2], q[3]]);
    return [p[0], p[1], p[2]];
  }
  /** The rotation taking +z onto the unit vector d. */
  function qFromZ(d) {
    const c = d[2];
    if (c < -0.999999) return [1, 0, 0, 0];
    const a = cross([0, 0, 1], d), w = 1 + c, n = Math.hypot(a[0], a[1], a[2], w);
    return [a[0] / n, a[1] / n, a[2] / n, w / n];
  }
  function nlerp(a, b, s) {
    const sign = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0 ? -1 : 1;
    const q = [0, 1, 2, 3].map((i) => (1 - s) * a[i] + s * sign * b[i]);
    const n = Math.hypot(q[0], q[1], q[2], q[3]) || 1;
    return q.map((x) => x / n);
  }

  // ---- WebGL ---------------------------------------------------------------
  const canvas = $("view");
  const gl = canvas.getContext("webgl", { antialias: true, preserveDrawingBuffer: true });
  if (!gl) {
    fail("WebGL is not available in this browser (it is needed to draw the robot); try another browser, " +
      "or enable hardware acceleration");
    return;
  }
  function compile(vs, fs) {
    const p = gl.createProgram();
    for (const [type, src] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error("shader: " + gl.getShaderInfoLog(s));
      gl.attachShader(p, s);
    }
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error("program: " + gl.getProgramInfoLog(p));
    const u = {};
    const n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS);
    for (let i = 0; i < n; i++) {
      const name = gl.getActiveUniform(p, i).name;
      u[name] = gl.getUniformLocation(p, name);
    }
    return { p, u, pos: gl.getAttribLocation(p, "pos"), nrm: gl.getAttribLocation(p, "nrm") };
  }
  const shaded = compile(
    `attribute vec3 pos; attribute vec3 nrm;
     uniform mat4 M; uniform mat4 VP; uniform vec3 invS;
     varying vec3 n; varying vec3 w;
     void main() {
       vec4 p = M * vec4(pos, 1.0);
       w = p.xyz;
       n = normalize(mat3(M) * (nrm * invS * invS));
       gl_Position = VP * p;
     }`,
    `precision mediump float;
     uniform vec3 color; uniform vec3 light; uniform float grid; uniform float alpha;
     uniform vec3 fade; uniform vec3 bg;
     varying vec3 n; varying vec3 w;
     void main() {
       vec3 c = color;
       float d = abs(dot(normalize(n), light));
       c = c * (0.42 + 0.62 * d);
       if (grid > 0.0) {
         vec2 g = floor(w.xy / grid);
         float k = mod(g.x + g.y, 2.0);
         c = mix(c, c * 0.92, k);
         float r = length(w.xy - fade.xy) / fade.z;
         c = mix(c, bg, smoothstep(0.35, 1.0, r));
       }
       gl_FragColor = vec4(c, alpha);
     }`);
  const flat = compile(
    `attribute vec3 pos; uniform mat4 VP; void main() { gl_Position = VP * vec4(pos, 1.0); }`,
    `precision mediump float; uniform vec3 color; void main() { gl_FragColor = vec4(color, 1.0); }`);

  function mesh(positions, normals, indices) {
    const m = { n: indices.length };
    m.p = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, m.p);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(positions), gl.STATIC_DRAW);
    m.nb = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, m.nb);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(normals), gl.STATIC_DRAW);
    m.i = gl.createBuffer();
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, m.i);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, new Uint16Array(indices), gl.STATIC_DRAW);
    return m;
  }
  /** A unit cube centred at the origin. */
  function cube() {
    const P = [], N = [], I = [];
    const faces = [[0, 1], [0, -1], [1, 1], [1, -1], [2, 1], [2, -1]];
    for (const [axis, sign] of faces) {
      const u = (axis + 1) % 3, v = (axis + 2) % 3, base = P.length / 3;
      for (const [a, b] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
        const p = [0, 0, 0], n = [0, 0, 0];
        p[axis] = 0.5 * sign; p[u] = 0.5 * a * sign; p[v] = 0.5 * b;
        n[axis] = sign;
        P.push(...p); N.push(...n);
      }
      I.push(base, base + 1, base + 2, base, base + 2, base + 3);
    }
    return mesh(P, N, I);
  }
  /** Radius 1, from z = -1/2 to 1/2, with caps. */
  function cylinder(k) {
    const P = [], N = [], I = [];
    for (let i = 0; i <= k; i++) {
      const a = (2 * Math.PI * i) / k, c = Math.cos(a), s = Math.sin(a);
      P.push(c, s, -0.5, c, s, 0.5); N.push(c, s, 0, c, s, 0);
    }
    for (let i = 0; i < k; i++) { const b = 2 * i; I.push(b, b + 2, b + 1, b + 1, b + 2, b + 3); }
    for (const z of [-0.5, 0.5]) {
      const centre = P.length / 3;
      P.push(0, 0, z); N.push(0, 0, Math.sign(z));
      for (let i = 0; i <= k; i++) {
        const a = (2 * Math.PI * i) / k;
        P.push(Math.cos(a), Math.sin(a), z); N.push(0, 0, Math.sign(z));
      }
      for (let i = 0; i < k; i++) I.push(centre, centre + 1 + i, centre + 2 + i);
    }
    return mesh(P, N, I);
  }
  function sphere(rings, segs) {
    const P = [], N = [], I = [];
    for (let i = 0; i <= rings; i++) {
      const th = (Math.PI * i) / rings;
      for (let j = 0; j <= segs; j++) {
        const ph = (2 * Math.PI * j) / segs;
        const p = [Math.sin(th) * Math.cos(ph), Math.sin(th) * Math.sin(ph), Math.cos(th)];
        P.push(...p); N.push(...p);
      }
    }
    for (let i = 0; i < rings; i++)
      for (let j = 0; j < segs; j++) {
        const a = i * (segs + 1) + j, b = a + segs + 1;
        I.push(a, b, a + 1, a + 1, b, b + 1);
      }
    return mesh(P, N, I);
  }
  /** Base radius 1 at z = 0, apex at z = 1. */
  function cone(k) {
    const P = [], N = [], I = [];
    for (let i = 0; i < k; i++) {
      const a = (2 * Math.PI * i) / k, c = Math.cos(a), s = Math.sin(a);
      P.push(c, s, 0, 0, 0, 1); N.push(c, s, 0.7, c, s, 0.7);
      I.push(2 * i, 2 * ((i + 1) % k), 2 * i + 1);
    }
    return mesh(P, N, I);
  }
  const MESH = { box: cube(), cylinder: cylinder(20), sphere: sphere(10, 18), cone: cone(18) };

  let VP = null, EYE = [0, 0, 1], ALPHA = 1, FADE = [0, 0, 1];
  const LIGHT = norm([0.35, -0.5, 0.8]), BG = [0.93, 0.945, 0.965];
  function draw(m, M, invS, color, grid, alpha) {
    const s = shaded;
    gl.useProgram(s.p);
    gl.uniformMatrix4fv(s.u.VP, false, VP);
    gl.uniformMatrix4fv(s.u.M, false, M);
    gl.uniform3fv(s.u.invS, invS);
    gl.uniform3fv(s.u.color, color);
    gl.uniform3fv(s.u.light, LIGHT);
    gl.uniform1f(s.u.grid, grid || 0);
    gl.uniform1f(s.u.alpha, alpha === undefined ? ALPHA : alpha);
    gl.uniform3fv(s.u.fade, FADE);
    gl.uniform3fv(s.u.bg, BG);
    gl.bindBuffer(gl.ARRAY_BUFFER, m.p);
    gl.enableVertexAttribArray(s.pos);
    gl.vertexAttribPointer(s.pos, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ARRAY_BUFFER, m.nb);
    gl.enableVertexAttribArray(s.nrm);
    gl.vertexAttribPointer(s.nrm, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, m.i);
    gl.drawElements(gl.TRIANGLES, m.n, gl.UNSIGNED_SHORT, 0);
  }
  /** A shape of `kind` with scale `s` at translation t, rotation q. */
  function shape(kind, t, q, s, color) {
    draw(MESH[kind], M4.pose(t, q, s), s.map((x) => 1 / x), color);
  }
  function rod(a, b, radius, color) {
    const d = sub(b, a), len = Math.hypot(d[0], d[1], d[2]);
    if (len < 1e-9) return;
    shape("cylinder", scale(add(a, b), 0.5), qFromZ(scale(d, 1 / len)), [radius, radius, len], color);
  }
  function arrow(from, f, k, radius, color) {
    const len = Math.hypot(f[0], f[1], f[2]) * k;
    if (len < 1e-6) return;
    const d = scale(f, k / len), head = Math.min(len * 0.35, radius * 5);
    const tip = add(from, scale(d, len)), neck = add(from, scale(d, len - head));
    rod(from, neck, radius, color);
    shape("cone", neck, qFromZ(d), [radius * 2.4, radius * 2.4, head], color);
  }
  const lineBuffer = gl.createBuffer();
  /** A ribbon of `width` along the points (x y z …), facing the camera. */
  function polyline(points, color, width) {
    const n = points.length / 3;
    if (n < 2) return;
    const strip = new Float32Array(6 * n);
    for (let i = 0; i < n; i++) {
      const p = [points[3 * i], points[3 * i + 1], points[3 * i + 2]];
      const a = Math.max(i - 1, 0), b = Math.min(i + 1, n - 1);
      const d = [points[3 * b] - points[3 * a], points[3 * b + 1] - points[3 * a + 1], points[3 * b + 2] - points[3 * a + 2]];
      let side = cross(d, sub(EYE, p));
      const len = Math.hypot(side[0], side[1], side[2]);
      side = len > 1e-12 ? scale(side, (0.5 * width) / len) : [0, 0, 0];
      strip.set(add(p, side), 6 * i);
      strip.set(sub(p, side), 6 * i + 3);
    }
    gl.useProgram(flat.p);
    gl.uniformMatrix4fv(flat.u.VP, false, VP);
    gl.uniform3fv(flat.u.color, color);
    gl.bindBuffer(gl.ARRAY_BUFFER, lineBuffer);
    gl.bufferData(gl.ARRAY_BUFFER, strip, gl.STREAM_DRAW);
    gl.enableVertexAttribArray(flat.pos);
    gl.vertexAttribPointer(flat.pos, 3, gl.FLOAT, false, 0, 0);
    gl.drawArrays(gl.TRIANGLE_STRIP, 0, 2 * n);
  }

  // ---- the runs ------------------------------------------------------------
  const TINTS = [null, [0.95, 0.55, 0.2]];
  const RUN_COLORS = ["#3b6fd1", "#e0812e"];
  const runs = data.runs.map((r, k) => prepare(r, k));
  function prepare(r, k) {
    const nb = r.robot.bodies.length, nf = r.robot.feet.length;
    const run = { r, k, nb, nf, t: r.t, T: r.t[r.t.length - 1], t0: r.t[0] };
    // Force arrows: the 95th percentile of |f| is a quarter of the robot's size.
    let extent = 0;
    const p0 = r.poses[0];
    for (let a = 0; a < nb; a++)
      for (let b = 0; b < nb; b++)
        extent = Math.max(extent, Math.hypot(p0[7 * a] - p0[7 * b], p0[7 * a + 1] - p0[7 * b + 1], p0[7 * a + 2] - p0[7 * b + 2]));
    for (let f = 0; f < nf; f++)
      extent = Math.max(extent, Math.hypot(r.feet[0][3 * f] - p0[0], r.feet[0][3 * f + 1] - p0[1], r.feet[0][3 * f + 2] - p0[2]) * 2);
    run.extent = Math.max(extent, r.robot.extent || 0, 0.1);
    if (r.forces) {
      const mags = [];
      for (const row of r.forces)
        for (let f = 0; f < nf; f++) {
          const m = Math.hypot(row[3 * f], row[3 * f + 1], row[3 * f + 2]);
          if (m > 0) mags.push(m);
        }
      mags.sort((a, b) => a - b);
      const p95 = mags.length ? mags[Math.floor(0.95 * (mags.length - 1))] : 1;
      run.forceScale = (0.25 * run.extent) / Math.max(p95, 1e-9);
    }
    return run;
  }
  const T0 = Math.min(...runs.map((r) => r.t0));
  const T1 = Math.max(...runs.map((r) => r.T));

  /** The segment [i, i+1] around time t and the fraction s in it. */
  function locate(t, times) {
    const n = times.length;
    if (n === 1 || t <= times[0]) return [0, 0, 0];
    if (t >= times[n - 1]) return [n - 1, n - 1, 0];
    let lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid;
    }
    const span = times[hi] - times[lo];
    return [lo, hi, span > 0 ? (t - times[lo]) / span : 1];
  }
  function bodyPose(run, t) {
    const [a, b, s] = locate(t, run.t), A = run.r.poses[a], B = run.r.poses[b], out = [];
    for (let j = 0; j < run.nb; j++) {
      const o = 7 * j;
      const pos = [0, 1, 2].map((i) => (1 - s) * A[o + i] + s * B[o + i]);
      const q = nlerp(A.slice(o + 3, o + 7), B.slice(o + 3, o + 7), s);
      out.push([pos, q]);
    }
    return out;
  }
  function feetAt(run, t) {
    const [a, b, s] = locate(t, run.t), A = run.r.feet[a], B = run.r.feet[b], out = [];
    for (let f = 0; f < run.nf; f++) out.push([0, 1, 2].map((i) => (1 - s) * A[3 * f + i] + s * B[3 * f + i]));
    return out;
  }
  function forcesAt(run, t) {
    if (!run.r.forces) return null;
    const [a, b, s] = locate(t, run.t), i = s < 0.5 ? a : b, row = run.r.forces[i], out = [];
    for (let f = 0; f < run.nf; f++) out.push([row[3 * f], row[3 * f + 1], row[3 * f + 2]]);
    return out;
  }
  function phaseAt(run, t) {
    const ps = run.r.phases || [];
    let found = null;
    for (const p of ps) if (p.kind !== "terminal" && t >= p.t0 - 1e-9 && (t < p.t1 || p.t0 === p.t1)) found = p;
    return found || (ps.length && t >= ps[ps.length - 1].t0 ? ps[ps.length - 1] : null);
  }
  function terrainAt(run, t) {
    let g = run.r.terrain[0];
    for (const e of run.r.terrain) if (e.from <= t + 1e-12) g = e;
    return g;
  }
  function tint(c, k) {
    const m = TINTS[k];
    return m ? [0.35 * c[0] + 0.65 * m[0], 0.35 * c[1] + 0.65 * m[1], 0.35 * c[2] + 0.65 * m[2]] : c;
  }

  // ---- camera --------------------------------------------------------------
  const cam = { az: -0.95, el: 0.38, dist: 2.6 * runs[0].extent, target: [0, 0, 0], pan: [0, 0, 0] };
  function rootAt(run, t) { return bodyPose(run, t)[0][0]; }
  const start = rootAt(runs[0], T0);
  cam.target = start.slice();
  function viewProj(aspect, t) {
    const follow = $("follow").checked;
    let target = cam.target;
    if (follow) {
      const ps = runs.map((r) => rootAt(r, Math.min(t, r.T)));
      target = scale(ps.reduce(add, [0, 0, 0]), 1 / ps.length);
      target[2] = Math.min(target[2], start[2]) * 0.5 + target[2] * 0.5;
    }
    target = add(target, cam.pan);
    const eye = add(target, scale([Math.cos(cam.el) * Math.cos(cam.az), Math.cos(cam.el) * Math.sin(cam.az), Math.sin(cam.el)], cam.dist));
    EYE = eye;
    FADE = [target[0], target[1], Math.max(6 * runs[0].extent, 1.5 * cam.dist)];
    return M4.mul(M4.perspective(0.7, aspect, cam.dist * 0.02, cam.dist * 50), M4.lookAt(eye, target, [0, 0, 1]));
  }

  // ---- state and controls --------------------------------------------------
  const params = new URLSearchParams(location.hash.replace(/^#/, ""));
  let time = params.has("t") ? Math.min(Math.max(parseFloat(params.get("t")) || 0, T0), T1) : T0;
  let playing = !params.has("t") && params.get("play") !== "0";
  let speed = 1;
  // The camera from the address: #az=…&el=… (radians), #zoom=… (distance factor).
  for (const key of ["az", "el"]) if (params.has(key) && isFinite(parseFloat(params.get(key)))) cam[key] = parseFloat(params.get(key));
  if (params.has("zoom") && parseFloat(params.get("zoom")) > 0) cam.dist /= parseFloat(params.get("zoom"));
  const layoutSel = $("layout");
  layoutSel.value = params.get("layout") || data.layout || "overlay";
  if (runs.length < 2) $("layout-box").style.display = "none";
  for (const [key, box] of [["forces", "show-forces"], ["trails", "show-trails"], ["follow", "follow"]])
    if (params.has(key)) $(box).checked = params.get(key) !== "0";
  const feetNames = [...new Set(runs.flatMap((r) => r.r.robot.feet))];
  const footSel = $("foot");
  for (const n of feetNames) {
    const o = document.createElement("option");
    o.value = n; o.textContent = n;
    footSel.appendChild(o);
  }
  if (params.has("foot") && feetNames.includes(params.get("foot"))) footSel.value = params.get("foot");
  if (!feetNames.length) footSel.parentElement.style.display = "none";

  $("legend").innerHTML = "";
  for (const run of runs) {
    const s = document.createElement("span"), i = document.createElement("i");
    i.style.background = RUN_COLORS[run.k];
    s.appendChild(i);
    s.appendChild(document.createTextNode(run.r.label + " (" + run.r.kind + ")"));
    $("legend").appendChild(s);
  }

  const slider = $("slider");
  function setTime(t) {
    time = Math.min(Math.max(t, T0), T1);
    slider.value = String(Math.round(((time - T0) / Math.max(T1 - T0, 1e-9)) * 10000));
    render();
  }
  slider.addEventListener("input", () => {
    playing = false;
    setTime(T0 + (slider.value / 10000) * (T1 - T0));
  });
  $("play").addEventListener("click", toggle);
  function toggle() {
    playing = !playing;
    if (playing && time >= T1) time = T0;
    last = null;
    if (playing) requestAnimationFrame(tick);
    render();
  }
  $("speed").addEventListener("change", (e) => { speed = parseFloat(e.target.value); });
  if (params.has("log")) $("log-gains").checked = params.get("log") !== "0";
  for (const id of ["show-forces", "show-trails", "follow", "layout", "foot", "log-gains"]) $(id).addEventListener("change", render);
  document.addEventListener("keydown", (e) => {
    if (e.target.tagName === "SELECT") return;
    if (e.code === "Space") { e.preventDefault(); toggle(); }
    const dt = runs[0].t.length > 1 ? (runs[0].T - runs[0].t0) / (runs[0].t.length - 1) : 0.01;
    if (e.code === "ArrowRight") { playing = false; setTime(time + dt); }
    if (e.code === "ArrowLeft") { playing = false; setTime(time - dt); }
  });
  let drag = null;
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("pointerdown", (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const right = [-Math.sin(cam.az), Math.cos(cam.az), 0], k = cam.dist * 0.002;
      cam.pan = add(cam.pan, add(scale(right, -dx * k), [0, 0, dy * k]));
    } else {
      cam.az -= dx * 0.008;
      cam.el = Math.min(Math.max(cam.el + dy * 0.008, -0.2), 1.5);
    }
    render();
  });
  canvas.addEventListener("wheel", (e) => {
    e.preventDefault();
    cam.dist *= Math.exp(e.deltaY * 0.001);
    render();
  }, { passive: false });
  window.addEventListener("resize", render);

  let last = null;
  function tick(now) {
    if (!playing || failed) return;
    if (last !== null) {
      time += ((now - last) / 1000) * speed;
      if (time >= T1) { time = T1; playing = false; }
    }
    last = now;
    setTime(time);
    if (playing) requestAnimationFrame(tick);
  }

  // ---- drawing -------------------------------------------------------------
  function resize(c) {
    const dpr = window.devicePixelRatio || 1, w = Math.max(1, Math.round(c.clientWidth * dpr)), h = Math.max(1, Math.round(c.clientHeight * dpr));
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    return [w, h];
  }
  function drawScene(list, t, x, y, w, h) {
    gl.viewport(x, y, w, h);
    gl.scissor(x, y, w, h);
    gl.clearColor(BG[0], BG[1], BG[2], 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    VP = viewProj(w / h, t);
    const g = terrainAt(list[0], t), size = 40 * runs[0].extent, c = rootAt(list[0], t);
    const gridStep = Math.pow(10, Math.round(Math.log10(runs[0].extent * 0.4)));
    draw(MESH.box, M4.pose([c[0], c[1], g.floor - 0.0005 * size], [0, 0, 0, 1], [size, size, 0.001 * size]),
      [1 / size, 1 / size, 1000 / size], [0.86, 0.87, 0.89], gridStep);
    // The blocks of every run shown (a solution has none; its simulation may).
    const seen = new Set();
    for (const run of list)
      for (const b of terrainAt(run, Math.min(t, run.T)).blocks) {
        const key = JSON.stringify(b);
        if (seen.has(key)) continue;
        seen.add(key);
        shape("box", b.center, [0, 0, 0, 1], b.size, [0.66, 0.52, 0.38]);
      }
    // The second of two overlaid runs is translucent, drawn last.
    list.forEach((run, i) => {
      const ghost = i > 0;
      ALPHA = ghost ? 0.5 : 1;
      gl.depthMask(!ghost);
      if (ghost) gl.enable(gl.BLEND); else gl.disable(gl.BLEND);
      drawRun(run, Math.min(t, run.T));
    });
    ALPHA = 1;
    gl.depthMask(true);
    gl.disable(gl.BLEND);
  }
  function drawRun(run, t) {
    const r = run.r, poses = bodyPose(run, t), rad = r.robot.radius;
    for (const [j, b] of r.robot.bodies.entries()) {
      const [p, q] = poses[j];
      for (const s of b.shapes) {
        const at = s.at, tp = add(p, qrot(q, at.slice(0, 3))), tq = qmul(q, at.slice(3, 7)), col = tint(s.color, run.k);
        if (s.type === "box") shape("box", tp, tq, s.size, col);
        else if (s.type === "sphere") shape("sphere", tp, tq, [s.radius, s.radius, s.radius], col);
        else if (s.type === "cylinder") shape("cylinder", tp, tq, [s.radius, s.radius, s.length], col);
        else if (s.type === "capsule") {
          shape("cylinder", tp, tq, [s.radius, s.radius, s.length], col);
          const axis = qrot(tq, [0, 0, s.length / 2]);
          for (const e of [add(tp, axis), sub(tp, axis)]) shape("sphere", e, tq, [s.radius, s.radius, s.radius], col);
        }
      }
    }
    const feet = feetAt(run, t), forces = forcesAt(run, t), phase = phaseAt(run, t);
    for (const [f, pos] of feet.entries()) {
      const name = r.robot.feet[f];
      const touching = forces ? forces[f][2] > 0 || Math.hypot(...forces[f]) > 0 : phase ? phase.contacts.includes(name) : false;
      const col = tint(touching ? [0.16, 0.62, 0.3] : [0.75, 0.22, 0.2], run.k);
      shape("sphere", pos, [0, 0, 0, 1], [rad * 1.7, rad * 1.7, rad * 1.7], col);
      if (!forces && touching) {
        const g = terrainAt(run, t);
        shape("cylinder", [pos[0], pos[1], g.floor + 0.0008], [0, 0, 0, 1], [rad * 3.2, rad * 3.2, 0.001], tint([0.2, 0.7, 0.35], run.k));
      }
      if (forces && $("show-forces").checked) arrow(pos, forces[f], run.forceScale, rad * 0.7, tint([0.85, 0.15, 0.55], run.k));
    }
    if ($("show-trails").checked) {
      const [, b] = locate(t, run.t), base = [], feetTrail = feet.map(() => []);
      for (let i = 0; i <= b && i < run.t.length; i++) {
        if (run.t[i] > t) break;
        const P = r.poses[i];
        base.push(P[0], P[1], P[2]);
        for (let f = 0; f < run.nf; f++) feetTrail[f].push(...r.feet[i].slice(3 * f, 3 * f + 3));
      }
      const root = poses[0][0];
      base.push(...root);
      polyline(base, run.k ? [0.8, 0.45, 0.1] : [0.15, 0.3, 0.75], rad * 0.6);
      for (const [f, tr] of feetTrail.entries()) {
        tr.push(...feet[f]);
        polyline(tr, run.k ? [0.85, 0.6, 0.3] : [0.25, 0.5, 0.3], rad * 0.45);
      }
    }
  }

  function render() {
    if (failed) return;
    const [w, h] = resize(canvas);
    gl.enable(gl.DEPTH_TEST);
    gl.enable(gl.SCISSOR_TEST);
    gl.blendFunc(gl.SRC_ALPHA, gl.ONE_MINUS_SRC_ALPHA);
    const side = runs.length === 2 && layoutSel.value === "side";
    if (side) {
      const half = Math.floor(w / 2);
      drawScene([runs[0]], time, 0, 0, half, h);
      drawScene([runs[1]], time, half, 0, w - half, h);
    } else {
      drawScene(runs, time, 0, 0, w, h);
    }
    viewLabels(side);
    $("play").textContent = playing ? "❚❚" : "▶";
    $("time").textContent = "t = " + time.toFixed(3) + " s";
    const notes = runs.flatMap((run) => run.r.notes || []);
    $("phase").textContent = runs.map((run) => describe(run, Math.min(time, run.T))).join("   |   ") +
      (notes.length ? "   (note: " + notes.join("; ") + ")" : "");
    plot();
  }
  /** The runs' names over their views. */
  function viewLabels(side) {
    const stage = $("stage");
    for (const old of stage.querySelectorAll(".view-label")) old.remove();
    const shown = side ? runs : runs.length > 1 ? runs : [];
    shown.forEach((run, i) => {
      const d = document.createElement("div");
      d.className = "view-label";
      d.style.left = side ? i * 50 + 1 + "%" : "1%";
      d.style.top = side ? "8px" : 8 + 22 * i + "px";
      d.style.borderColor = RUN_COLORS[run.k];
      d.textContent = run.r.label + (side ? "" : i ? " (translucent)" : "");
      stage.appendChild(d);
    });
  }
  function describe(run, t) {
    const label = runs.length > 1 ? run.r.label + ": " : "";
    if (run.r.forces) {
      const f = forcesAt(run, t), on = run.r.robot.feet.filter((n, i) => f[i][2] > 0 || Math.hypot(...f[i]) > 0);
      return label + "in contact: " + (on.length ? on.join(" ") : "none (flight)");
    }
    const p = phaseAt(run, t), knot = locate(t, run.t)[0];
    if (!p) return label + "knot " + knot;
    if (!run.nf) return label + "knot " + knot + " · phase “" + p.name + "” (" + p.kind + ")";
    const contacts = p.contacts.length ? p.contacts.join(" ") : "none (flight)";
    return label + "knot " + knot + " · phase “" + p.name + "” (" + p.kind + ") · contacts: " + contacts;
  }

  // ---- the plot strip ------------------------------------------------------
  function plot() {
    const c = $("plot"), [w, h] = resize(c), ctx = c.getContext("2d"), dpr = window.devicePixelRatio || 1;
    ctx.clearRect(0, 0, w, h);
    ctx.font = 11 * dpr + "px system-ui, sans-serif";
    const foot = footSel.value;
    const hasForce = runs.some((r) => r.r.plot && r.r.robot.feet.includes(foot));
    const panels = [{ title: "impedance |Kp| (solid), |Kd| (dashed)" + ($("log-gains").checked ? ", log scale" : ""), kind: "gains" }];
    if (foot) panels.push({ title: hasForce ? "normal force of " + foot + " (N)" : "planned contact of " + foot, kind: hasForce ? "force" : "contact" });
    const pw = w / panels.length;
    panels.forEach((p, k) => panel(ctx, p, k * pw, 0, pw, h, dpr, foot));
  }
  function panel(ctx, p, x0, y0, w, h, dpr, foot) {
    const L = 46 * dpr, R = 12 * dpr, Tm = 16 * dpr, B = 18 * dpr;
    const X = (t) => x0 + L + ((t - T0) / Math.max(T1 - T0, 1e-9)) * (w - L - R);
    const series = [];
    for (const run of runs) {
      const r = run.r, color = RUN_COLORS[run.k];
      if (p.kind === "gains" && r.gains) {
        const end = r.gains.end === undefined || r.gains.end === null ? run.T : r.gains.end;
        series.push({ t: r.gains.t, v: r.gains.kp, end, color, dash: [] });
        series.push({ t: r.gains.t, v: r.gains.kd, end, color, dash: [5 * dpr, 3 * dpr] });
      } else if (p.kind === "force" && r.plot) {
        const f = r.robot.feet.indexOf(foot);
        if (f >= 0) series.push({ t: r.plot.t, v: r.plot.fz.map((row) => row[f]), color, dash: [], line: true });
      } else if (p.kind === "contact") {
        const bars = (r.phases || []).filter((q) => q.contacts.includes(foot) && q.kind !== "terminal");
        series.push({ bars, color, row: run.k });
      }
    }
    let vmax = 0, vmin = Infinity;
    for (const s of series) if (s.v) for (const v of s.v) if (isFinite(v)) { vmax = Math.max(vmax, v); if (v > 0) vmin = Math.min(vmin, v); }
    const log = p.kind === "gains" && $("log-gains").checked && vmax > 0;
    vmax = vmax > 0 ? vmax * (log ? 1.5 : 1.08) : 1;
    vmin = isFinite(vmin) ? vmin / 1.5 : vmax / 10;
    const Y = log
      ? (v) => y0 + h - B - (Math.log(Math.max(v, vmin) / vmin) / Math.log(vmax / vmin)) * (h - Tm - B)
      : (v) => y0 + h - B - (v / vmax) * (h - Tm - B);
    ctx.fillStyle = "#374151";
    ctx.fillText(p.title, x0 + L, y0 + 12 * dpr);
    ctx.strokeStyle = "#d1d5db";
    ctx.lineWidth = dpr;
    ctx.beginPath();
    ctx.moveTo(x0 + L, y0 + Tm); ctx.lineTo(x0 + L, y0 + h - B); ctx.lineTo(x0 + w - R, y0 + h - B);
    ctx.stroke();
    ctx.fillStyle = "#6b7280";
    if (p.kind !== "contact") {
      const ticks = log ? [vmin, Math.sqrt(vmin * vmax), vmax] : [0, vmax / 2, vmax];
      for (const v of ticks) ctx.fillText(v >= 100 ? v.toFixed(0) : v.toPrecision(2), x0 + 4 * dpr, Y(v) + 4 * dpr);
    }
    for (const t of [T0, (T0 + T1) / 2, T1]) ctx.fillText(t.toFixed(2) + " s", X(t) - 14 * dpr, y0 + h - 4 * dpr);
    for (const s of series) {
      ctx.strokeStyle = ctx.fillStyle = s.color;
      ctx.lineWidth = 1.5 * dpr;
      ctx.setLineDash(s.dash || []);
      if (s.bars) {
        const rowH = (h - Tm - B) / 2.6;
        ctx.globalAlpha = 0.55;
        for (const b of s.bars) ctx.fillRect(X(b.t0), y0 + Tm + s.row * rowH * 1.2 + 4 * dpr, Math.max(X(b.t1) - X(b.t0), dpr), rowH);
        ctx.globalAlpha = 1;
        continue;
      }
      ctx.beginPath();
      for (let i = 0; i < s.t.length; i++) {
        const v = s.v[i];
        if (!isFinite(v)) continue;
        if (s.line) { i ? ctx.lineTo(X(s.t[i]), Y(v)) : ctx.moveTo(X(s.t[i]), Y(v)); continue; }
        const t1 = i + 1 < s.t.length ? s.t[i + 1] : s.end;
        if (i === 0) ctx.moveTo(X(s.t[i]), Y(v)); else ctx.lineTo(X(s.t[i]), Y(v));
        ctx.lineTo(X(t1), Y(v));
      }
      ctx.stroke();
    }
    ctx.setLineDash([]);
    ctx.strokeStyle = "#111827";
    ctx.lineWidth = dpr;
    ctx.beginPath();
    ctx.moveTo(X(time), y0 + Tm); ctx.lineTo(X(time), y0 + h - B);
    ctx.stroke();
  }

  setTime(time);
  body.dataset.status = "ready";
  if (playing) requestAnimationFrame(tick);
})();
