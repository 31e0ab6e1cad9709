// The page of `impulse live --serve`: one self-contained HTML file (no external scripts, styles
// or fonts) that polls /api/stats, reloads /frame.png at the rate the viewer picks, draws P(I)
// and the flow velocity on canvases, and sends the controls to /api/command.
// `?set=KEY:VALUE[,KEY:VALUE...]` in the address changes those controls through the page itself
// once it has loaded (the browser test uses it; so can a bookmark).
#pragma once

namespace impulse::cli {

inline constexpr const char* kLivePage = R"impulse_html(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>impulse live</title>
<style>
body{font:14px/1.4 sans-serif;margin:0;display:flex;gap:16px;padding:12px;background:#fafafa;color:#222}
#left{flex:0 0 auto}#right{flex:1 1 auto;min-width:360px}
img#frame{height:86vh;border:1px solid #ccc;background:#fff}
fieldset{border:1px solid #ccc;margin:0 0 10px 0;padding:8px}legend{font-weight:bold}
label{display:inline-block;width:150px}input[type=number]{width:90px}
table{border-collapse:collapse}td{padding:1px 8px 1px 0}td.v{font-family:monospace;text-align:right}
canvas{background:#fff;border:1px solid #ccc;display:block;margin-bottom:8px}
#msg{font-family:monospace;white-space:pre-wrap;min-height:2.8em;color:#333}
#msg.err{color:#b00}
button{margin:2px}
</style></head><body>
<div id="left"><img id="frame" alt="the hopper, live" src="/frame.png"></div>
<div id="right">
<fieldset><legend>Simulation</legend>
<button id="run">Pause</button>
<label for="rate" style="width:auto">cap (collisions/s, 0 = none)</label> <input id="rate" type="number" min="0" step="1000" value="0">
<label for="fps" style="width:auto">frames/s</label> <select id="fps"><option>1</option><option>2</option><option selected>4</option><option>10</option></select>
</fieldset>
<fieldset><legend>Parameters (applied to the running system)</legend>
<div><label for="hopper.opening">opening (d)</label><input id="hopper.opening" data-key="hopper.opening" type="number" step="0.5"></div>
<div><label for="hopper.sieve_reflect">sieve reflection p</label><input id="hopper.sieve_reflect" data-key="hopper.sieve_reflect" type="number" step="0.05" min="0" max="1"></div>
<div><label for="physics.restitution">restitution μ</label><input id="physics.restitution" data-key="physics.restitution" type="number" step="0.01" min="0" max="1"></div>
<div><label for="physics.gravity">gravity (g)</label><input id="physics.gravity" data-key="physics.gravity" type="number" step="0.1" min="0"></div>
</fieldset>
<fieldset><legend>Actions</legend>
<button id="saveframe">Save frame</button><button id="savecheckpoint">Save checkpoint</button><button id="reset">Reset statistics</button><button id="quit">Stop server</button>
<a id="download" href="/frame.png" download="impulse-frame.png">download the frame</a>
</fieldset>
<div id="msg"></div>
<table id="stats"></table>
<canvas id="pi" width="520" height="260"></canvas>
<canvas id="vf" width="520" height="160"></canvas>
</div>
<script>
"use strict";
const $ = (id) => document.getElementById(id);
let running = true, lastStats = null, ended = false;
function say(text, bad) { const m = $("msg"); m.textContent = text; m.className = bad ? "err" : ""; }
async function command(body) {
  try {
    const r = await fetch("/api/command", {method: "POST", headers: {"Content-Type": "application/json"}, body: JSON.stringify(body)});
    const j = await r.json();
    say(j.ok ? j.message : ("refused: " + j.error), !j.ok);
    return j;
  } catch (e) { say(ended ? "the session has ended" : "no answer from the server (has the session ended?)", true); return {ok: false}; }
}
// After Stop (or when the server has gone) nothing more is asked: the page says so instead.
function end(text) {
  if (ended) return;
  ended = true;
  clearInterval(timer);
  for (const b of document.querySelectorAll("button, input, select")) b.disabled = true;
  document.title = "impulse live (ended)";
  say(text, false);
}
$("run").onclick = async () => { const j = await command({command: running ? "pause" : "run"}); if (j.ok) { running = !running; $("run").textContent = running ? "Pause" : "Run"; } };
$("rate").onchange = () => command({command: "rate", value: Number($("rate").value)});
$("saveframe").onclick = () => command({command: "frame"});
$("savecheckpoint").onclick = () => command({command: "save"});
$("reset").onclick = () => command({command: "reset"});
$("quit").onclick = async () => {
  const j = await command({command: "quit"});
  if (j.ok) end("the session has ended" + (lastStats ? " at event " + lastStats.event : "") + "; start impulse live --serve again for a new one");
};
for (const input of document.querySelectorAll("input[data-key]")) {
  input.onchange = async () => {
    input.dataset.editing = "";
    const j = await command({command: "set", key: input.dataset.key, value: Number(input.value)});
    input.dataset.applied = j.ok ? input.value : "";
    delete input.dataset.editing;
    refresh();
  };
  input.onfocus = () => { input.dataset.editing = "1"; };
  input.onblur = () => { delete input.dataset.editing; };
}
// The frame: the next one is asked for when the last has arrived, at the rate chosen.
const img = $("frame");
img.onload = img.onerror = () => setTimeout(() => { if (!ended) img.src = "/frame.png?t=" + Date.now(); }, 1000 / Number($("fps").value));
function fmt(x, d) { return x === null || x === undefined ? "-" : (typeof x === "number" ? x.toFixed(d) : String(x)); }
function plot(canvas, xs, ys, opt) {
  const c = canvas.getContext("2d"), W = canvas.width, H = canvas.height, L = 48, B = 26, T = 16, R = 8;
  c.clearRect(0, 0, W, H); c.font = "11px sans-serif"; c.fillStyle = "#222"; c.strokeStyle = "#888";
  c.strokeRect(L, T, W - L - R, H - T - B);
  const pts = [];
  for (let k = 0; k < xs.length; ++k) if (ys[k] !== null && isFinite(ys[k]) && (!opt.log || ys[k] > 0)) pts.push([xs[k], opt.log ? Math.log10(ys[k]) : ys[k]]);
  c.fillText(opt.title, L, 11);
  if (pts.length < 2) return;
  const x0 = opt.x0 ?? Math.min(...pts.map(p => p[0])), x1 = opt.x1 ?? Math.max(...pts.map(p => p[0]));
  let y0 = Math.min(...pts.map(p => p[1])), y1 = Math.max(...pts.map(p => p[1]));
  if (opt.log) { y0 = Math.floor(y0); y1 = Math.ceil(y1); } else { const pad = 0.1 * (y1 - y0 || 1); y0 -= pad; y1 += pad; }
  const X = (x) => L + (W - L - R) * (x - x0) / (x1 - x0 || 1), Y = (y) => H - B - (H - T - B) * (y - y0) / (y1 - y0 || 1);
  c.fillText(opt.log ? "1e" + y1 : y1.toFixed(2), 2, T + 8); c.fillText(opt.log ? "1e" + y0 : y0.toFixed(2), 2, H - B);
  c.fillText(x0.toFixed(1), L, H - 8); c.fillText(x1.toFixed(1), W - R - 24, H - 8); c.fillText(opt.xlabel, (W - L) / 2, H - 8);
  c.strokeStyle = "#1f77b4"; c.lineWidth = 2; c.beginPath();
  pts.forEach((p, k) => (k ? c.lineTo(X(p[0]), Y(p[1])) : c.moveTo(X(p[0]), Y(p[1])))); c.stroke();
}
let misses = 0;
async function refresh() {
  if (ended) return;
  try {
    const s = await (await fetch("/api/stats")).json();
    lastStats = s;
    running = s.running; $("run").textContent = running ? "Pause" : "Run";
    for (const input of document.querySelectorAll("input[data-key]")) {
      const key = input.dataset.key.split(".")[1];
      if (!input.dataset.editing && document.activeElement !== input && s[key] !== undefined) input.value = s[key];
    }
    const rows = [["event", s.event, 0], ["time", s.time, 3], ["collisions since the last change", s.since_change, 0],
      ["flow velocity v_f", s.flow_velocity, 3], ["± error", s.flow_velocity_error, 3], ["mean impulse ⟨I⟩", s.mean_impulse, 4],
      ["P(I_peak)/P(I_min)", s.ratio_peak_min, 2], ["± error", s.ratio_error, 2], ["S_max", s.s_max, 2],
      ["frequent fraction", s.frequent_fraction, 4], ["opening", s.opening, 2], ["sieve reflection", s.sieve_reflect, 2],
      ["restitution", s.restitution, 3], ["gravity", s.gravity, 2], ["rate cap", s.rate_cap, 0]];
    $("stats").innerHTML = rows.map(r => `<tr><td>${r[0]}</td><td class="v" id="stat-${r[0].replace(/[^a-z_]/gi, "_")}">${fmt(r[1], r[2])}</td></tr>`).join("");
    plot($("pi"), s.p_i.map((_, k) => 0.025 + 0.05 * k), s.p_i, {log: true, x0: 0, x1: 6, title: "P(I) since the last change (log scale)", xlabel: "I / ⟨I⟩"});
    plot($("vf"), s.flow_history.map(p => p[0]), s.flow_history.map(p => p[1]), {log: false, title: "flow velocity v_f", xlabel: "simulated time"});
    document.body.dataset.event = s.event;
    misses = 0;
  } catch (e) {
    // The server is gone (stopped with Ctrl-C, or from another page) when it does not answer
    // three times running: the session has ended.
    if (++misses >= 3) end("the session has ended (the server no longer answers)");
    else say("no answer from the server yet", true);
  }
}
const timer = setInterval(refresh, 1000);
refresh().then(() => {
  // ?set=KEY:VALUE,... changes those controls through the page, as a viewer would.
  const set = new URLSearchParams(location.search).get("set");
  if (!set) return;
  for (const item of set.split(",")) {
    const [key, value] = item.split(":");
    const input = document.querySelector(`input[data-key="${key}"]`);
    if (!input) { say("no control for " + key, true); continue; }
    input.value = value;
    input.dispatchEvent(new Event("change"));
  }
});
</script></body></html>
)impulse_html";

}  // namespace impulse::cli
