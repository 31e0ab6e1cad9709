// The page of `impulse live --serve`: one self-contained HTML file (no external scripts, styles
// or fonts) that polls /api/stats, reloads /frame.png at the rate the viewer picks, draws P(I)
// and the flow velocity on canvases, and sends the controls to /api/command.
// The parameter controls are made from the "steerable" list of /api/stats (the keys `set`
// takes, kSteerableKeys), so a key made steerable gets its control here without a page edit.
// `?set=KEY:VALUE[,KEY:VALUE...]` in the address changes those controls through the page itself
// once it has loaded (a bookmark can use it).
#pragma once

namespace impulse::cli {

inline constexpr const char* kLivePage = R"impulse_html(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>impulse live</title>
<style>
body{font:14px/1.4 sans-serif;margin:0;display:flex;gap:16px;padding:12px;background:#fafafa;color:#222}
#left{flex:0 0 auto}#right{flex:1 1 auto;min-width:360px}
img#frame{height:86vh;border:1px solid #ccc;background:#fff}
fieldset{border:1px solid #ccc;margin:0 0 10px 0;padding:8px}legend{font-weight:bold}
form.param{margin:2px 0}form.param label{display:inline-block;width:210px}input[type=number]{width:90px}
table{border-collapse:collapse}td{padding:1px 8px 1px 0}td.v{font-family:monospace;text-align:right}
canvas{background:#fff;border:1px solid #ccc;display:block;margin-bottom:8px}
#state{font-weight:bold}#state.stopped{color:#b00}
#msg{font-family:monospace;white-space:pre-wrap;min-height:2.8em;color:#333}
#msg.err{color:#b00}
button{margin:2px}
</style></head><body>
<div id="left"><img id="frame" alt="the hopper, live" src="/frame.png"></div>
<div id="right">
<fieldset><legend>Simulation</legend>
<span id="state">connecting</span>
<button id="run">Pause</button>
<label for="rate">cap (collisions/s, 0 = none)</label> <input id="rate" type="number" min="0" step="1000" value="0">
<label for="fps">frames/s</label> <select id="fps"><option>1</option><option>2</option><option selected>4</option><option>10</option></select>
</fieldset>
<fieldset><legend>Parameters (applied to the running system: Enter or apply)</legend><div id="params"></div></fieldset>
<fieldset><legend>Actions</legend>
<button id="saveframe">Save frame</button><button id="savecheckpoint">Save checkpoint</button><button id="reset">Reset statistics</button><button id="quit">Stop server</button>
<a id="download" href="/frame.png" download="impulse-frame.png">download the frame</a>
</fieldset>
<div id="msg"></div>
<table id="stats"></table>
<canvas id="pi" width="560" height="300"></canvas>
<canvas id="vf" width="560" height="220"></canvas>
</div>
<script>
"use strict";
const $ = (id) => document.getElementById(id);
let running = true, lastStats = null, ended = false;
function say(text, bad) { const m = $("msg"); m.textContent = text; m.className = bad ? "err" : ""; }
function show_state(text, stopped) { const st = $("state"); st.textContent = text; st.className = stopped ? "stopped" : ""; }
async function command(body) {
  let j;
  try {
    const r = await fetch("/api/command", {method: "POST", headers: {"Content-Type": "application/json"}, body: JSON.stringify(body)});
    j = await r.json();
  } catch (e) {
    // No answer: the server has gone when it does not answer a cheap question either.
    try { await fetch("/api/progress"); say("no answer from the server to " + body.command + "; try again", true); }
    catch (e2) { end("the server no longer answers"); }
    return {ok: false};
  }
  say(j.ok ? j.message : ("refused: " + j.error), !j.ok);
  return j;
}
// After Stop, or when the server has gone, nothing more is asked: the page says so instead.
function end(why) {
  if (ended) return;
  ended = true;
  clearInterval(timer);
  for (const b of document.querySelectorAll("button, input, select")) b.disabled = true;
  document.title = "impulse live (server stopped)";
  show_state("server stopped", true);
  say("server stopped: " + why + (lastStats ? ", at event " + lastStats.event : "") + ". Start impulse live --serve again for a new session.", false);
}
$("run").onclick = async () => { const j = await command({command: running ? "pause" : "run"}); if (j.ok) { running = !running; $("run").textContent = running ? "Pause" : "Run"; show_state(running ? "running" : "paused"); } };
$("rate").onchange = () => command({command: "rate", value: Number($("rate").value)});
$("saveframe").onclick = () => command({command: "frame"});
$("savecheckpoint").onclick = () => command({command: "save"});
$("reset").onclick = () => command({command: "reset"});
$("quit").onclick = async () => { const j = await command({command: "quit"}); if (j.ok) end("stopped from this page"); };
// One form per steerable key, made from the list the server sends (once; again if it changes).
let controlKeys = "";
function make_controls(steerable) {
  const keys = steerable.map(p => p.key).join(",");
  if (keys === controlKeys) return;
  controlKeys = keys;
  const box = $("params");
  box.textContent = "";
  for (const p of steerable) {
    const form = document.createElement("form"), label = document.createElement("label");
    const input = document.createElement("input"), apply = document.createElement("button");
    form.className = "param"; form.dataset.key = p.key;
    input.id = "set-" + p.key; input.type = "number"; input.step = "any"; input.dataset.key = p.key; input.title = p.help;
    label.htmlFor = input.id; label.title = p.help;
    label.textContent = p.key + (p.unit && p.unit !== "-" ? " (" + p.unit + ")" : "");
    apply.type = "submit"; apply.textContent = "apply";
    form.append(label, input, apply);
    form.onsubmit = async (ev) => {
      ev.preventDefault();
      input.dataset.editing = "1";
      await command({command: "set", key: p.key, value: Number(input.value)});
      delete input.dataset.editing;
      refresh();
    };
    input.onfocus = () => { input.dataset.editing = "1"; };
    input.onblur = () => { delete input.dataset.editing; };
    box.append(form);
  }
}
// The frame: the next one is asked for when the last has arrived, at the rate chosen.
const img = $("frame");
img.onload = img.onerror = () => setTimeout(() => { if (!ended) img.src = "/frame.png?t=" + Date.now(); }, 1000 / Number($("fps").value));
function fmt(x, d) { return x === null || x === undefined ? "-" : (typeof x === "number" ? x.toFixed(d) : String(x)); }
// Round values in [lo, hi], at least `min` of them: the widest step of 1, 2 or 5 times a power
// of ten that gives that many (so at most about 2.5 min + 1).
function ticks(lo, hi, min) {
  if (!(hi > lo)) return {at: [lo], digits: 2};
  let e = Math.ceil(Math.log10(hi - lo)), step;
  for (;; --e) { step = [5, 2, 1].map(m => m * Math.pow(10, e)).find(s => (hi - lo) / s >= min - 1e-9); if (step) break; }
  const at = [];
  for (let k = Math.ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; ++k) at.push(k * step);
  return {at, digits: Math.max(0, -e)};
}
const SUP = {"-": "\u207b", "0": "\u2070", "1": "\u00b9", "2": "\u00b2", "3": "\u00b3", "4": "\u2074", "5": "\u2075", "6": "\u2076", "7": "\u2077", "8": "\u2078", "9": "\u2079"};
const decade = (k) => "10" + String(k).split("").map(c => SUP[c]).join("");
// A line plot with ticks and labels along both axes and axis titles (with units); what it drew
// is left in the canvas's data-* attributes (xticks, yticks, xtitle, ytitle) for a reader.
function plot(canvas, xs, ys, opt) {
  const c = canvas.getContext("2d"), W = canvas.width, H = canvas.height, L = 70, B = 44, T = 20, R = 14;
  c.clearRect(0, 0, W, H); c.font = "11px sans-serif"; c.fillStyle = "#222"; c.strokeStyle = "#888"; c.lineWidth = 1;
  c.strokeRect(L, T, W - L - R, H - T - B);
  c.textAlign = "left"; c.fillText(opt.title, L, 13);
  c.textAlign = "center"; c.fillText(opt.xtitle, L + (W - L - R) / 2, H - 6);
  c.save(); c.translate(13, T + (H - T - B) / 2); c.rotate(-Math.PI / 2); c.fillText(opt.ytitle, 0, 0); c.restore();
  Object.assign(canvas.dataset, {xtitle: opt.xtitle, ytitle: opt.ytitle, xticks: "", yticks: ""});
  const pts = [];
  for (let k = 0; k < xs.length; ++k) if (ys[k] !== null && isFinite(ys[k]) && (!opt.log || ys[k] > 0)) pts.push([xs[k], opt.log ? Math.log10(ys[k]) : ys[k]]);
  if (pts.length < 2) { c.fillText("not measured yet", L + (W - L - R) / 2, T + (H - T - B) / 2); return; }
  const x0 = opt.x0 ?? Math.min(...pts.map(p => p[0])), x1 = opt.x1 ?? Math.max(...pts.map(p => p[0]));
  let y0 = Math.min(...pts.map(p => p[1])), y1 = Math.max(...pts.map(p => p[1]));
  if (opt.log) { y0 = Math.floor(y0); y1 = Math.max(Math.ceil(y1), y0 + 1); } else { const pad = 0.1 * (y1 - y0 || Math.abs(y1) || 1); y0 -= pad; y1 += pad; }
  const X = (x) => L + (W - L - R) * (x - x0) / (x1 - x0 || 1), Y = (y) => H - B - (H - T - B) * (y - y0) / (y1 - y0 || 1);
  const xt = ticks(x0, x1, 4), xl = xt.at.map(v => v.toFixed(xt.digits));
  let yt, yl;
  if (opt.log) {
    const every = Math.ceil((y1 - y0) / 8);
    yt = []; for (let k = y0; k <= y1; k += every) yt.push(k);
    yl = yt.map(decade);
  } else {
    const t = ticks(y0, y1, 4); yt = t.at; yl = yt.map(v => v.toFixed(t.digits));
  }
  c.strokeStyle = "#ddd"; c.beginPath();
  xt.at.forEach(v => { c.moveTo(X(v), T); c.lineTo(X(v), H - B); });
  yt.forEach(v => { c.moveTo(L, Y(v)); c.lineTo(W - R, Y(v)); });
  c.stroke();
  c.strokeStyle = "#444"; c.beginPath();
  xt.at.forEach(v => { c.moveTo(X(v), H - B); c.lineTo(X(v), H - B + 5); });
  yt.forEach(v => { c.moveTo(L - 5, Y(v)); c.lineTo(L, Y(v)); });
  c.stroke();
  c.textAlign = "center"; xt.at.forEach((v, k) => c.fillText(xl[k], X(v), H - B + 17));
  c.textAlign = "right"; yt.forEach((v, k) => c.fillText(yl[k], L - 8, Y(v) + 4));
  Object.assign(canvas.dataset, {xticks: xl.join("|"), yticks: yl.join("|")});
  c.strokeStyle = "#1f77b4"; c.lineWidth = 2; c.beginPath();
  pts.forEach((p, k) => (k ? c.lineTo(X(p[0]), Y(p[1])) : c.moveTo(X(p[0]), Y(p[1])))); c.stroke();
}
let misses = 0;
async function refresh() {
  if (ended) return;
  let s;
  try {
    const r = await fetch("/api/stats");
    s = await r.json();
    if (!r.ok) throw new Error(s.error);
  } catch (e) {
    // The server is gone (stopped with Ctrl-C, or from another page) when it does not answer
    // three times running.
    if (++misses >= 3) end("the server no longer answers");
    else show_state("no answer from the server yet", true);
    return;
  }
  misses = 0;
  lastStats = s;
  running = s.running; $("run").textContent = running ? "Pause" : "Run";
  show_state(running ? "running" : "paused");
  make_controls(s.steerable);
  for (const p of s.steerable) {
    const input = document.querySelector(`input[data-key="${p.key}"]`);
    if (input && !input.dataset.editing && document.activeElement !== input) input.value = p.value;
  }
  const rows = [["event", s.event, 0], ["time", s.time, 3], ["collisions since the last change", s.since_change, 0],
    ["flow velocity v_f", s.flow_velocity, 3], ["± error", s.flow_velocity_error, 3], ["mean impulse ⟨I⟩", s.mean_impulse, 4],
    ["P(I_peak)/P(I_min)", s.ratio_peak_min, 2], ["± error", s.ratio_error, 2], ["S_max", s.s_max, 2],
    ["frequent fraction", s.frequent_fraction, 4], ...s.steerable.map(p => [p.key, p.value, 3]), ["rate cap", s.rate_cap, 0]];
  $("stats").innerHTML = rows.map(r => `<tr><td>${r[0]}</td><td class="v" id="stat-${r[0].replace(/[^a-z_]/gi, "_")}">${fmt(r[1], r[2])}</td></tr>`).join("");
  plot($("pi"), s.p_i.map((_, k) => 0.025 + 0.05 * k), s.p_i,
       {log: true, x0: 0, x1: 6, title: "P(I) since the last change", xtitle: "I / ⟨I⟩ (dimensionless)", ytitle: "P(I / ⟨I⟩) (dimensionless, log)"});
  plot($("vf"), s.flow_history.map(p => p[0]), s.flow_history.map(p => p[1]),
       {log: false, title: "flow velocity since the last change", xtitle: "simulated time t (√(d/g))", ytitle: "v_f (√(g d))"});
  document.body.dataset.event = s.event;
}
const timer = setInterval(refresh, 1000);
refresh().then(() => {
  // ?set=KEY:VALUE,... changes those controls through the page, as a viewer would.
  const set = new URLSearchParams(location.search).get("set");
  if (!set) return;
  for (const item of set.split(",")) {
    const [key, value] = item.split(":");
    const form = document.querySelector(`form[data-key="${key}"]`);
    if (!form) { say("no control for " + key, true); continue; }
    form.querySelector("input").value = value;
    form.requestSubmit();
  }
});
</script></body></html>
)impulse_html";

}  // namespace impulse::cli
