// SPDX-License-Identifier: GPL-3.0-or-later
// A small WebGL point viewer for the finished views, and a reader for their binary PLY.
"use strict";

// The vertices' x, y, z of a binary little-endian PLY (any other properties skipped).
function parsePlyPositions(buffer) {
  const bytes = new Uint8Array(buffer);
  const end = new TextDecoder().decode(bytes.subarray(0, Math.min(bytes.length, 4096))).indexOf("end_header\n");
  if (end < 0) throw new Error("not a PLY file");
  const header = new TextDecoder().decode(bytes.subarray(0, end)).split("\n");
  if (!header.some((l) => l.startsWith("format binary_little_endian"))) throw new Error("not a binary little-endian PLY");
  const sizes = { char: 1, uchar: 1, int8: 1, uint8: 1, short: 2, ushort: 2, int16: 2, uint16: 2,
                  int: 4, uint: 4, int32: 4, uint32: 4, float: 4, float32: 4, double: 8, float64: 8 };
  let count = 0, stride = 0, inVertex = false;
  const offsets = {};
  for (const line of header) {
    const w = line.trim().split(/\s+/);
    if (w[0] === "element") { inVertex = w[1] === "vertex"; if (inVertex) count = parseInt(w[2], 10); }
    else if (w[0] === "property" && inVertex) {
      if (w[1] === "list") throw new Error("list property in the vertices");
      offsets[w[2]] = { at: stride, type: w[1] };
      stride += sizes[w[1]];
    }
  }
  const view = new DataView(buffer, end + "end_header\n".length);
  const out = new Float32Array(count * 3);
  for (let i = 0; i < count; ++i)
    ["x", "y", "z"].forEach((axis, k) => {
      const o = offsets[axis];
      out[3 * i + k] = o.type.startsWith("double") || o.type === "float64"
          ? view.getFloat64(i * stride + o.at, true) : view.getFloat32(i * stride + o.at, true);
    });
  return out;
}

class PointViewer {
  constructor(canvas) {
    this.canvas = canvas;
    this.gl = canvas.getContext("webgl", { preserveDrawingBuffer: true });
    this.clouds = [];
    this.yaw = 0.6; this.pitch = -0.5; this.distance = 3;
    this.centre = [0, 0, 0]; this.radius = 1;
    if (!this.gl) return;
    const gl = this.gl;
    const shader = (type, src) => { const s = gl.createShader(type); gl.shaderSource(s, src); gl.compileShader(s); return s; };
    this.program = gl.createProgram();
    gl.attachShader(this.program, shader(gl.VERTEX_SHADER,
      "attribute vec3 p; uniform mat4 m; uniform float size; varying float depth;" +
      "void main() { gl_Position = m * vec4(p, 1.0); gl_PointSize = size; depth = gl_Position.z / gl_Position.w; }"));
    gl.attachShader(this.program, shader(gl.FRAGMENT_SHADER,
      "precision mediump float; uniform vec3 colour; varying float depth;" +
      "void main() { gl_FragColor = vec4(colour * (1.1 - 0.5 * depth), 1.0); }"));
    gl.linkProgram(this.program);
    let dragging = null;
    canvas.addEventListener("pointerdown", (e) => { dragging = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
    canvas.addEventListener("pointerup", () => { dragging = null; });
    canvas.addEventListener("pointermove", (e) => {
      if (!dragging) return;
      this.turn((e.clientX - dragging[0]) * 0.01, (e.clientY - dragging[1]) * 0.01);
      dragging = [e.clientX, e.clientY];
    });
    canvas.addEventListener("wheel", (e) => { e.preventDefault(); this.zoom(e.deltaY > 0 ? 1.1 : 0.9); }, { passive: false });
    canvas.addEventListener("keydown", (e) => {
      const keys = { ArrowLeft: [-0.1, 0], ArrowRight: [0.1, 0], ArrowUp: [0, -0.1], ArrowDown: [0, 0.1] };
      if (keys[e.key]) { this.turn(...keys[e.key]); e.preventDefault(); }
      if (e.key === "+" || e.key === "=") this.zoom(0.9);
      if (e.key === "-") this.zoom(1.1);
    });
  }
  turn(dyaw, dpitch) { this.yaw += dyaw; this.pitch = Math.max(-1.5, Math.min(1.5, this.pitch + dpitch)); this.draw(); }
  zoom(f) { this.distance *= f; this.draw(); }
  // A view's points, already in the object's frame.
  add(positions) {
    if (!this.gl) return;
    const gl = this.gl, buffer = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, positions, gl.STATIC_DRAW);
    this.clouds.push({ buffer, count: positions.length / 3, hue: this.clouds.length * 0.13 });
    if (this.clouds.length === 1) this.frame(positions);
    this.draw();
  }
  frame(p) {
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < p.length; i += 3) for (let k = 0; k < 3; ++k) { lo[k] = Math.min(lo[k], p[i + k]); hi[k] = Math.max(hi[k], p[i + k]); }
    this.centre = lo.map((v, k) => (v + hi[k]) / 2);
    this.radius = Math.max(1e-6, Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2);
  }
  matrix() {
    const w = this.canvas.width, h = this.canvas.height, f = 1 / Math.tan(0.4), n = 0.01, far = 100;
    const cy = Math.cos(this.yaw), sy = Math.sin(this.yaw), cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
    const s = 1 / this.radius, c = this.centre;
    // view = translate(0, 0, -distance) * rotX(pitch) * rotZ(yaw) * scale(s) * translate(-c), column-major for GL.
    const r = [cy, sy * cp, sy * sp, -sy, cy * cp, cy * sp, 0, -sp, cp];
    const t = [0, 1, 2].map((i) => -s * (r[i] * c[0] + r[3 + i] * c[1] + r[6 + i] * c[2]));
    const v = [s * r[0], s * r[1], s * r[2], 0, s * r[3], s * r[4], s * r[5], 0, s * r[6], s * r[7], s * r[8], 0,
               t[0], t[1], t[2] - this.distance, 1];
    const a = f * h / w, b = (far + n) / (n - far), d = 2 * far * n / (n - far);
    const m = new Float32Array(16);
    for (let col = 0; col < 4; ++col) {
      const x = v[4 * col], y = v[4 * col + 1], z = v[4 * col + 2], wv = v[4 * col + 3];
      m.set([a * x, f * y, b * z + d * wv, -z], 4 * col);
    }
    return m;
  }
  draw() {
    if (!this.gl) return;
    const gl = this.gl;
    gl.viewport(0, 0, this.canvas.width, this.canvas.height);
    gl.clearColor(0.125, 0.14, 0.16, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.useProgram(this.program);
    gl.uniformMatrix4fv(gl.getUniformLocation(this.program, "m"), false, this.matrix());
    gl.uniform1f(gl.getUniformLocation(this.program, "size"), 1.5);
    const p = gl.getAttribLocation(this.program, "p");
    for (const c of this.clouds) {
      const h = c.hue % 1, rgb = [0, 1 / 3, 2 / 3].map((o) => 0.55 + 0.45 * Math.cos(2 * Math.PI * (h + o)));
      gl.uniform3fv(gl.getUniformLocation(this.program, "colour"), rgb);
      gl.bindBuffer(gl.ARRAY_BUFFER, c.buffer);
      gl.enableVertexAttribArray(p);
      gl.vertexAttribPointer(p, 3, gl.FLOAT, false, 0, 0);
      gl.drawArrays(gl.POINTS, 0, c.count);
    }
  }
  clear() { this.clouds = []; this.draw(); }
}
