// SPDX-License-Identifier: GPL-3.0-or-later
// The rig's page: log in with the device's token, then preview, jog, scan, watch, download.
"use strict";

const $ = (id) => document.getElementById(id);
let token = sessionStorage.getItem("sherd-token") || "";
let viewer = null, shownViews = 0, shownSession = "";

async function api(path, options = {}) {
  const headers = Object.assign({ Authorization: "Bearer " + token }, options.body ? { "Content-Type": "application/json" } : {});
  const res = await fetch(path, Object.assign({}, options, { headers }));
  if (res.status === 401) { showLogin("The token was refused."); throw new Error("not logged in"); }
  if (!res.ok) {
    let message = res.statusText;
    try { message = (await res.json()).error || message; } catch (e) { /* not JSON */ }
    throw new Error(message);
  }
  return res;
}
const post = (path, body) => api(path, { method: "POST", body: JSON.stringify(body || {}) });

function showLogin(message) {
  $("app").hidden = true;
  $("login").hidden = false;
  $("login-error").textContent = message || "";
  $("token").focus();
}

async function login(value) {
  const res = await fetch("/api/login", { method: "POST", headers: { "Content-Type": "application/json" },
                                          body: JSON.stringify({ token: value }) });
  if (!res.ok) { showLogin("Wrong token."); return; }
  token = value;
  sessionStorage.setItem("sherd-token", token);
  $("login").hidden = true;
  $("app").hidden = false;
  viewer = viewer || new PointViewer($("viewer"));
  const status = await (await api("/api/status")).json();
  $("rig-name").textContent = status.rig + (status.virtual ? " (virtual)" : "");
  $("exposure").value = status.exposure_us;
  $("scan-views").value = status.views;
  await Promise.all([refreshPreview(), refreshSessions()]);
  poll();
}

function drawHistogram(h) {
  const c = $("histogram"), g = c.getContext("2d"), top = Math.max(...h, 1);
  g.clearRect(0, 0, c.width, c.height);
  h.forEach((v, i) => {
    g.fillStyle = i === h.length - 1 ? "#c0392b" : i < 4 ? "#2e6fd8" : "#555";
    const bar = Math.max(v > 0 ? 1 : 0, (Math.log1p(v) / Math.log1p(top)) * c.height);
    g.fillRect(i * (c.width / h.length), c.height - bar, c.width / h.length - 1, bar);
  });
}

let previewBusy = false;
async function refreshPreview() {
  if (previewBusy) return;
  previewBusy = true;
  try {
    const q = new URLSearchParams({ pattern: $("pattern").value, exposure_us: $("exposure").value || "" });
    if (!$("exposure").value) q.delete("exposure_us");
    const res = await api("/api/preview.jpg?" + q);
    const stats = JSON.parse(res.headers.get("X-Sherd-Stats"));
    const url = URL.createObjectURL(await res.blob());
    const old = $("frame").src;
    $("frame").src = url;
    if (old.startsWith("blob:")) URL.revokeObjectURL(old);
    $("live").textContent = res.headers.get("X-Sherd-Live") === "1" ? "Live" : "A scan holds the camera: the last frame before it";
    drawHistogram(stats.histogram);
    $("saturated").textContent = (100 * stats.saturated).toFixed(2) + " %";
    $("dark").textContent = (100 * stats.dark).toFixed(1) + " %";
    $("suggested").textContent = Math.round(stats.suggested_exposure_us) + " µs";
    $("suggested").dataset.value = Math.round(stats.suggested_exposure_us);
    $("sharpness").textContent = stats.sharpness.toFixed(1);
  } catch (e) {
    $("live").textContent = e.message;
  } finally {
    previewBusy = false;
  }
}

function rowFor(s) {
  const tr = document.createElement("tr");
  for (const text of [s.name, s.kind === "calibration" ? "calibration, " + s.status : s.status, String(s.views ?? "")]) {
    const td = document.createElement("td");
    td.textContent = text;
    tr.appendChild(td);
  }
  const td = document.createElement("td");
  const download = document.createElement("button");
  download.type = "button";
  download.textContent = "Download";
  download.setAttribute("aria-label", "Download session " + s.name);
  download.addEventListener("click", () => downloadSession(s.name));
  td.appendChild(download);
  if (s.kind !== "calibration" && (s.status === "stopped" || s.status === "scanning")) {
    const resume = document.createElement("button");
    resume.type = "button";
    resume.textContent = "Resume";
    resume.addEventListener("click", () => post("/api/scans/resume", { name: s.name }).then(poll, (e) => { $("scan-error").textContent = e.message; }));
    td.appendChild(resume);
  }
  tr.appendChild(td);
  return tr;
}

async function refreshSessions() {
  const list = await (await api("/api/sessions")).json();
  $("session-rows").replaceChildren(...list.map(rowFor));
}

async function downloadSession(name) {
  const blob = await (await api("/api/sessions/" + encodeURIComponent(name) + ".tar")).blob();
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name + ".tar";
  document.body.appendChild(a);
  a.click();
  a.remove();
}

// The finished views' points in the object's frame (object_from_camera = camera_from_object⁻¹).
async function showNewViews(name) {
  // Before the scan's first view is written there is no session.json yet: nothing to show.
  const session = await api("/api/sessions/" + encodeURIComponent(name) + "/file/session.json")
      .then((res) => res.json()).catch(() => null);
  const views = session && session.views ? session.views : [];
  for (; shownViews < views.length; ++shownViews) {
    const v = views[shownViews];
    if (!v.file) continue;
    const ply = await (await api("/api/sessions/" + encodeURIComponent(name) + "/file/" + v.file)).arrayBuffer();
    const p = parsePlyPositions(ply), m = v.camera_from_object;
    if (m && m.length === 16) {
      for (let i = 0; i < p.length; i += 3) {  // R^T (p - t)
        const x = p[i] - m[3], y = p[i + 1] - m[7], z = p[i + 2] - m[11];
        p[i] = m[0] * x + m[4] * y + m[8] * z;
        p[i + 1] = m[1] * x + m[5] * y + m[9] * z;
        p[i + 2] = m[2] * x + m[6] * y + m[10] * z;
      }
    }
    viewer.add(p);
  }
}

let polling = null;
async function poll() {
  clearTimeout(polling);
  try {
    const s = await (await api("/api/status")).json();
    const scan = s.scan || {};
    const done = scan.views ? Math.round((100 * scan.view) / scan.views) : scan.state === "complete" ? 100 : 0;
    $("progress").value = done;
    $("progress").setAttribute("aria-valuenow", done);
    $("scan-error").textContent = "";
    if (s.platter_deg !== null && s.platter_deg !== undefined) $("angle").textContent = s.platter_deg.toFixed(1);
    $("start").disabled = s.scanning;
    $("stop").disabled = !s.scanning;
    $("calibrate").disabled = s.scanning;
    if (scan.name && scan.kind === "calibration") {
      $("scan-state").textContent = `calibration ${scan.name}: ${scan.state}` +
          (scan.step ? `, ${scan.step} ${scan.view || 0} of ${scan.views || "?"}` : "") +
          (scan.state === "complete" ? `, camera RMS ${Number(scan.camera_rms_px || 0).toFixed(3)} px` : "") +
          (scan.message ? ` — ${scan.message}` : "");
      $("instruction").textContent = s.scanning ? scan.instruction || "" : (scan.warnings || []).join(" ");
      if (!s.scanning) await refreshSessions();
    } else if (scan.name) {
      const eta = Math.round(scan.eta_s || 0);
      $("scan-state").textContent = `${scan.name}: ${scan.state}, ${scan.view || 0} of ${scan.views || "?"} views (${done} %)` +
          (s.scanning ? `, ${scan.points} points in the last view, about ${eta} s left` : "") +
          (scan.message ? ` — ${scan.message}` : "");
      if (scan.name !== shownSession) { shownSession = scan.name; shownViews = 0; viewer.clear(); }
      await showNewViews(scan.name);
      if (!s.scanning) await refreshSessions();
    }
    if ($("auto").checked) await refreshPreview();
  } catch (e) {
    $("scan-error").textContent = e.message;
  }
  polling = setTimeout(poll, 1000);
}

$("login-form").addEventListener("submit", (e) => { e.preventDefault(); login($("token").value.trim()); });
$("refresh").addEventListener("click", refreshPreview);
$("pattern").addEventListener("change", refreshPreview);
$("use-suggested").addEventListener("click", () => { if ($("suggested").dataset.value) { $("exposure").value = $("suggested").dataset.value; refreshPreview(); } });
document.querySelectorAll("[data-jog]").forEach((b) => b.addEventListener("click", async () => {
  try {
    const t = await (await post("/api/turntable/jog", { degrees: Number(b.dataset.jog) })).json();
    $("angle").textContent = t.angle_deg.toFixed(1);
    await refreshPreview();
  } catch (e) { $("scan-error").textContent = e.message; }
}));
$("scan-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  $("scan-error").textContent = "";
  try {
    await post("/api/scans", { name: $("scan-name").value, views: Number($("scan-views").value) || 0, object: $("scan-object").value });
    poll();
  } catch (err) { $("scan-error").textContent = err.message; }
});
$("calibration-form").addEventListener("submit", async (e) => {
  e.preventDefault();
  $("scan-error").textContent = "";
  const skip = ["camera", "projector", "turntable"].filter((step) => !$("cal-" + step).checked);
  try {
    await post("/api/calibrations", { name: $("cal-name").value, held_poses: Number($("cal-held").value),
                                      platter_views: Number($("cal-platter").value), skip });
    poll();
  } catch (err) { $("scan-error").textContent = err.message; }
});
$("stop").addEventListener("click", () => post("/api/scans/stop").then(poll, (e) => { $("scan-error").textContent = e.message; }));

if (token) login(token); else showLogin();
