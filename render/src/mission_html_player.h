// The replay page's template: its style and player script, around the mission's JSON.
#pragma once

#include <string_view>

namespace ecaso::render {

inline constexpr std::string_view kPlayerHead = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<title>ECASO replay</title>
<style>
body{margin:0;font:14px "DejaVu Sans",sans-serif;background:#fff;color:#1c1e24}
header{padding:8px 12px;display:flex;gap:16px;align-items:baseline;flex-wrap:wrap}
header h1{font-size:18px;margin:0}
#controls{padding:4px 12px;display:flex;gap:10px;align-items:center;flex-wrap:wrap}
#slider{flex:1;min-width:200px}
#stage{position:relative;margin:0 12px}
canvas{border:1px solid #bec3cb;background:#fff;display:block}
#tip{position:absolute;pointer-events:none;background:rgba(255,255,255,.92);border:1px solid #888;padding:3px 6px;font-size:12px;display:none;white-space:pre}
.muted{color:#606670}.near{color:#f08c00}.hit{color:#e41a1c}
</style></head><body>
<header><h1 id="title"></h1><span id="facts" class="muted"></span></header>
<div id="controls">
<button id="play" type="button">Play</button>
<input id="slider" type="range" min="0" max="0" value="0" aria-label="time">
<span id="clock"></span>
<label>speed <select id="speed"><option value="0.5">0.5×</option><option value="1">1×</option><option value="2">2×</option><option value="4" selected>4×</option><option value="10">10×</option><option value="30">30×</option></select></label>
<label><input id="rings" type="checkbox" checked> rings</label>
<span id="now"></span>
</div>
<div id="stage"><canvas id="view" width="900" height="700"></canvas><div id="tip"></div></div>
<p class="muted" style="margin:6px 12px">Dots are UAVs, rings half their required distance: rings overlap when a pair is closer than required (<span class="near">orange</span>), bodies when they collide (<span class="hit">red</span>). Hover a UAV for its id, speed and estimate.</p>
<script id="mission" type="application/json">)HTML";

inline constexpr std::string_view kPlayerTail = R"HTML(</script>
<script>
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("mission").textContent);
  const unit = data.unit;
  function bytesOf(b64) {
    const text = atob(b64);
    const out = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) out[i] = text.charCodeAt(i);
    return new DataView(out.buffer);
  }
  function ints(b64, width) {
    const view = bytesOf(b64);
    const n = view.byteLength / width;
    const out = new Int32Array(n);
    for (let i = 0; i < n; i++) out[i] = width === 2 ? view.getInt16(2 * i, true) : view.getInt32(4 * i, true);
    return out;
  }
  // Decoded paths, metres.
  const uavs = data.uavs.map(function (u) {
    const xs = new Float64Array(u.n), ys = new Float64Array(u.n);
    const d = ints(u.d, u.dw);
    let x = u.x0, y = u.y0;
    for (let i = 0; i < u.n; i++) {
      if (i > 0) { x += d[2 * (i - 1)]; y += d[2 * (i - 1) + 1]; }
      xs[i] = x / unit; ys[i] = y / unit;
    }
    const e = u.e ? ints(u.e, u.ew) : null;
    return {id: u.id, n: u.n, r: u.r, req: u.req, extra: u.extra, xs: xs, ys: ys, e: e};
  });
  const steps = Math.max(1, data.points);
  const closeRaw = data.close ? bytesOf(data.close) : new DataView(new ArrayBuffer(0));
  const closeByStep = new Map();
  for (let i = 0; i + 16 <= closeRaw.byteLength; i += 16) {
    const s = closeRaw.getUint32(i, true);
    if (!closeByStep.has(s)) closeByStep.set(s, []);
    closeByStep.get(s).push([closeRaw.getUint32(i + 4, true), closeRaw.getUint32(i + 8, true), closeRaw.getUint32(i + 12, true)]);
  }
  const box = data.box.map(function (v) { return v / unit; });
  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const slider = document.getElementById("slider");
  const play = document.getElementById("play");
  const speed = document.getElementById("speed");
  const rings = document.getElementById("rings");
  const tip = document.getElementById("tip");
  document.getElementById("title").textContent = data.name;
  document.getElementById("facts").textContent = uavs.length + " UAVs · τ = " + data.tau + " s · " + data.status +
      " · " + data.collisions + " collisions · " + data.close_count + " close pair-steps";
  slider.max = String(steps - 1);
  let maxExtra = 0;
  for (const u of uavs) maxExtra = Math.max(maxExtra, u.extra || 0);
  function fit() {
    const width = Math.max(320, Math.min(window.innerWidth - 30, 1400));
    const aspect = (box[3] - box[1]) / Math.max(1e-9, box[2] - box[0]);
    canvas.width = width;
    canvas.height = Math.max(240, Math.min(Math.round(width * aspect), Math.round(window.innerHeight * 0.8)));
  }
  function scale() {
    return Math.min(canvas.width / (box[2] - box[0]), canvas.height / (box[3] - box[1]));
  }
  function px(x, y) {
    const s = scale();
    const ox = (canvas.width - s * (box[2] - box[0])) / 2, oy = (canvas.height - s * (box[3] - box[1])) / 2;
    return [ox + (x - box[0]) * s, canvas.height - oy - (y - box[1]) * s];
  }
  function colourOf(u) {
    const f = maxExtra > 0 ? Math.min(1, (u.extra || 0) / maxExtra) : 0;
    const lo = [150, 190, 220], hi = [8, 48, 107];
    return "rgb(" + lo.map(function (c, k) { return Math.round(c + (hi[k] - c) * f); }).join(",") + ")";
  }
  function drawZones() {
    for (const z of data.zones) {
      ctx.beginPath();
      if (z.c) {
        const c = px(z.c[0] / unit, z.c[1] / unit);
        ctx.arc(c[0], c[1], (z.r + z.buffer) / unit * scale(), 0, 2 * Math.PI);
        ctx.fillStyle = "#e2dcd2"; ctx.fill();
        ctx.beginPath();
        ctx.arc(c[0], c[1], z.r / unit * scale(), 0, 2 * Math.PI);
      } else {
        for (const ring of z.rings) {
          for (let i = 0; i + 1 < ring.length; i += 2) {
            const p = px(ring[i] / unit, ring[i + 1] / unit);
            if (i === 0) ctx.moveTo(p[0], p[1]); else ctx.lineTo(p[0], p[1]);
          }
          ctx.closePath();
        }
      }
      ctx.fillStyle = "#b8bec9"; ctx.fill("evenodd");
      ctx.strokeStyle = "#7a8290"; ctx.lineWidth = 1; ctx.stroke();
    }
  }
  let step = 0, playing = false, last = 0, carry = 0, hover = -1;
  function positionAt(u, s) { return s < u.n ? [u.xs[s], u.ys[s]] : null; }
  function draw() {
    ctx.fillStyle = "#ffffff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
    const a = px(box[0], box[3]), b = px(box[2], box[1]);
    ctx.fillStyle = "#f5f7fa"; ctx.fillRect(a[0], a[1], b[0] - a[0], b[1] - a[1]);
    drawZones();
    const s = scale();
    const trail = 8;
    ctx.lineWidth = 1.2;
    for (const u of uavs) {
      if (step >= u.n) continue;
      ctx.strokeStyle = colourOf(u); ctx.globalAlpha = 0.5;
      ctx.beginPath();
      for (let i = Math.max(0, step - trail); i <= step; i++) {
        const p = px(u.xs[i], u.ys[i]);
        if (i === Math.max(0, step - trail)) ctx.moveTo(p[0], p[1]); else ctx.lineTo(p[0], p[1]);
      }
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
    for (let k = 0; k < uavs.length; k++) {
      const u = uavs[k], p = positionAt(u, step);
      if (!p) continue;
      const c = px(p[0], p[1]);
      ctx.fillStyle = colourOf(u);
      if (rings.checked && u.req / 2 * s >= 3) {
        ctx.strokeStyle = colourOf(u); ctx.globalAlpha = 0.6; ctx.lineWidth = 1;
        ctx.beginPath(); ctx.arc(c[0], c[1], u.req / 2 * s, 0, 2 * Math.PI); ctx.stroke(); ctx.globalAlpha = 1;
      }
      ctx.beginPath(); ctx.arc(c[0], c[1], Math.max(2.5, u.r * s), 0, 2 * Math.PI); ctx.fill();
    }
    const close = closeByStep.get(step) || [];
    let hits = 0;
    for (const [ia, ib, hit] of close) {
      const pa = positionAt(uavs[ia], step), pb = positionAt(uavs[ib], step);
      if (!pa || !pb) continue;
      hits += hit;
      const colour = hit ? "#e41a1c" : "#f08c00";
      const ca = px(pa[0], pa[1]), cb = px(pb[0], pb[1]);
      ctx.strokeStyle = colour; ctx.fillStyle = colour; ctx.lineWidth = 2.5;
      ctx.beginPath(); ctx.moveTo(ca[0], ca[1]); ctx.lineTo(cb[0], cb[1]); ctx.stroke();
      for (const c of [ca, cb]) {
        ctx.beginPath(); ctx.arc(c[0], c[1], Math.max(6, uavs[ia].req / 2 * s), 0, 2 * Math.PI); ctx.stroke();
        ctx.beginPath(); ctx.arc(c[0], c[1], 3, 0, 2 * Math.PI); ctx.fill();
      }
    }
    if (hover >= 0 && step < uavs[hover].n) {
      const c = px(uavs[hover].xs[step], uavs[hover].ys[step]);
      ctx.strokeStyle = "#1c1e24"; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(c[0], c[1], 8, 0, 2 * Math.PI); ctx.stroke();
    }
    document.getElementById("clock").textContent = "t = " + (step * data.tau).toFixed(1) + " s · step " + step + " / " + (steps - 1);
    document.getElementById("now").textContent = (close.length - hits) + " near, " + hits + " colliding";
    slider.value = String(step);
    updateTip();
  }
  let mouse = null;
  function updateTip() {
    if (hover < 0 || !mouse || step >= uavs[hover].n) { tip.style.display = "none"; return; }
    const u = uavs[hover];
    const next = Math.min(step + 1, u.n - 1), prev = next - 1;
    const v = prev >= 0 ? Math.hypot(u.xs[next] - u.xs[prev], u.ys[next] - u.ys[prev]) / data.tau : 0;
    let text = u.id + "\nspeed " + v.toFixed(2) + " m/s\nat (" + u.xs[step].toFixed(1) + ", " + u.ys[step].toFixed(1) + ") m";
    if (u.e && step < u.n - 1) {
      const ex = u.xs[step] + u.e[2 * step] / unit, ey = u.ys[step] + u.e[2 * step + 1] / unit;
      text += "\nestimate (" + ex.toFixed(1) + ", " + ey.toFixed(1) + ") m, off " + Math.hypot(ex - u.xs[step], ey - u.ys[step]).toFixed(2) + " m";
    }
    tip.textContent = text;
    tip.style.display = "block";
    tip.style.left = (mouse[0] + 14) + "px";
    tip.style.top = (mouse[1] + 10) + "px";
  }
  canvas.addEventListener("mousemove", function (event) {
    const rect = canvas.getBoundingClientRect();
    mouse = [event.clientX - rect.left, event.clientY - rect.top];
    let best = -1, bestDistance = 10;
    for (let k = 0; k < uavs.length; k++) {
      const p = positionAt(uavs[k], step);
      if (!p) continue;
      const c = px(p[0], p[1]);
      const d = Math.hypot(c[0] - mouse[0], c[1] - mouse[1]);
      if (d < bestDistance) { best = k; bestDistance = d; }
    }
    hover = best;
    draw();
  });
  canvas.addEventListener("mouseleave", function () { hover = -1; mouse = null; draw(); });
  function frame(now) {
    if (!playing) return;
    carry += (now - last) / 1000 * Number(speed.value) / data.tau;
    last = now;
    const advance = Math.floor(carry);
    if (advance > 0) {
      carry -= advance;
      step = Math.min(steps - 1, step + advance);
      draw();
      if (step >= steps - 1) { setPlaying(false); return; }
    }
    requestAnimationFrame(frame);
  }
  function setPlaying(on) {
    playing = on;
    play.textContent = on ? "Pause" : "Play";
    if (on) {
      if (step >= steps - 1) step = 0;
      last = performance.now(); carry = 0;
      requestAnimationFrame(frame);
    }
  }
  play.addEventListener("click", function () { setPlaying(!playing); });
  slider.addEventListener("input", function () { step = Number(slider.value); draw(); });
  rings.addEventListener("change", draw);
  window.addEventListener("resize", function () { fit(); draw(); });
  fit();
  draw();
  // For tests and scripts: the step, and where a UAV is drawn now (canvas pixels) with its id.
  window.ecasoReplay = {steps: steps, step: function () { return step; }, uavs: uavs.length,
    pixelOf: function (k) { const c = px(uavs[k].xs[Math.min(step, uavs[k].n - 1)], uavs[k].ys[Math.min(step, uavs[k].n - 1)]); return [c[0], c[1], uavs[k].id]; }};
})();
</script>
</body></html>
)HTML";

}  // namespace ecaso::render
