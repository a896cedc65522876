// The monitor's page: one WebSocket of JSON messages (hello, point, quality), canvas plots of
// the last window_s seconds, the status strip and the quality table. `window.monitorView`
// keeps what the page plots, for people with a console open and for the browser test.
"use strict";

const COLOURS = ["#1565c0", "#c62828", "#2e7d32", "#ef6c00", "#6a1b9a", "#00838f",
  "#ad1457", "#4e342e", "#283593", "#558b2f", "#f9a825", "#37474f"];

const view = {
  hello: null,
  points: [],          // every point of the window, oldest first
  statusLog: [],       // {status, names, seq, wallMs}: each change of the status word
  quality: null,
};
window.monitorView = view;

function bitNames(status) {
  if (!view.hello) return [];
  return view.hello.status_bits.filter(([bit]) => (status & bit) !== 0).map(([, name]) => name);
}

function buildStrip() {
  const strip = document.getElementById("status-strip");
  strip.textContent = "";
  for (const [bit, name] of view.hello.status_bits) {
    const span = document.createElement("span");
    span.className = "bit";
    span.dataset.bit = bit;
    span.dataset.name = name;
    span.textContent = name;
    strip.appendChild(span);
  }
}

function channelLabel(c) {
  const muscles = view.hello.channel_muscles[c] || [];
  return muscles.length ? `ch ${c} (${muscles.join(", ")})` : `ch ${c}`;
}

function showStatus(point) {
  const strip = document.getElementById("status-strip");
  const shown = point.status_any;
  for (const span of strip.children) {
    const on = (shown & Number(span.dataset.bit)) !== 0;
    span.classList.toggle("on", on);
    if (span.dataset.name === "CHANNEL_FAULT") {
      span.textContent = on && point.faulted_channels.length
        ? "CHANNEL_FAULT: " + point.faulted_channels.map(channelLabel).join(", ")
        : "CHANNEL_FAULT";
    }
  }
  const names = bitNames(shown).join("|") || "-";
  if (strip.dataset.status !== String(shown)) {
    strip.dataset.status = String(shown);
    strip.dataset.names = names;
    view.statusLog.push({ status: shown, names, seq: point.seq, wallMs: Date.now() });
    if (view.statusLog.length > 1000) view.statusLog.shift();
  }
}

function onPoint(point) {
  view.points.push(point);
  const oldest = point.t_s - view.hello.window_s;
  while (view.points.length && view.points[0].t_s < oldest) view.points.shift();
  document.body.dataset.lastSeq = String(point.seq);
  showStatus(point);
}

function percent(x) { return x == null ? "–" : (100 * x).toFixed(1) + " %"; }
function fixed(x, digits) { return x == null ? "–" : x.toFixed(digits); }

function onQuality(quality) {
  view.quality = quality;
  const body = document.querySelector("#quality tbody");
  body.textContent = "";
  const last = view.points[view.points.length - 1];
  const faulted = new Set(last ? last.faulted_channels : []);
  for (const row of quality.channels) {
    const tr = document.createElement("tr");
    const cells = [
      `ch ${row.channel}`,
      (view.hello.channel_muscles[row.channel] || []).join(", ") || "–",
      row.rest_rms_v == null ? "–" : (row.rest_rms_v * 1e6).toFixed(1),
      row.mains_share == null ? "–" : `${percent(row.mains_share)} at ${row.mains_hz} Hz`,
      percent(row.saturated_share),
      fixed(row.flat_s, 2),
      row.mvc_ratio == null ? "–" : row.mvc_ratio.toFixed(2),
    ];
    for (const text of cells) {
      const td = document.createElement("td");
      td.textContent = text;
      tr.appendChild(td);
    }
    if (faulted.has(row.channel)) tr.firstChild.classList.add("fault");
    body.appendChild(tr);
  }
}

// One plot: series of [t_s, value] taken from the window's points.
function legend(id, names) {
  const div = document.getElementById(id);
  if (div.dataset.names === names.join()) return;
  div.dataset.names = names.join();
  div.textContent = "";
  names.forEach((name, k) => {
    const span = document.createElement("span");
    span.style.color = COLOURS[k % COLOURS.length];
    span.textContent = "■ " + name;
    div.appendChild(span);
  });
}

function drawPlot(canvasId, legendId, names, valueOf, fixedRange) {
  const canvas = document.getElementById(canvasId);
  const width = canvas.clientWidth, height = canvas.clientHeight;
  if (canvas.width !== width || canvas.height !== height) {
    canvas.width = width;
    canvas.height = height;
  }
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, width, height);
  legend(legendId, names);
  const points = view.points;
  if (points.length < 2) return;
  const tEnd = points[points.length - 1].t_s, tStart = tEnd - view.hello.window_s;
  let [lo, hi] = fixedRange || [Infinity, -Infinity];
  if (!fixedRange) {
    for (const p of points) for (let k = 0; k < names.length; k++) {
      const v = valueOf(p, k);
      if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
    }
    if (!(hi > lo)) { lo -= 1; hi += 1; }
  }
  const left = 48, x = t => left + (t - tStart) / (tEnd - tStart) * (width - left - 4);
  const y = v => height - 14 - (v - lo) / (hi - lo) * (height - 20);
  ctx.fillStyle = "#666";
  ctx.font = "11px system-ui";
  ctx.fillText(hi.toPrecision(3), 2, 12);
  ctx.fillText(lo.toPrecision(3), 2, height - 14);
  ctx.fillText("−" + view.hello.window_s + " s", left, height - 2);
  ctx.fillText("now", width - 24, height - 2);
  if (lo < 0 && hi > 0) {
    ctx.strokeStyle = "#ccc";
    ctx.beginPath(); ctx.moveTo(left, y(0)); ctx.lineTo(width, y(0)); ctx.stroke();
  }
  for (let k = 0; k < names.length; k++) {
    ctx.strokeStyle = COLOURS[k % COLOURS.length];
    ctx.beginPath();
    let pen = false;
    for (const p of points) {
      const v = valueOf(p, k);
      if (!Number.isFinite(v)) { pen = false; continue; }
      if (pen) ctx.lineTo(x(p.t_s), y(v)); else ctx.moveTo(x(p.t_s), y(v));
      pen = true;
    }
    ctx.stroke();
  }
}

function draw() {
  if (view.hello) {
    drawPlot("plot-torque", "legend-torque", ["net", "flexor", "extensor"],
      (p, k) => [p.net_nm, p.flexor_nm, p.extensor_nm][k]);
    drawPlot("plot-activations", "legend-activations", view.hello.muscles,
      (p, k) => p.activations[k], [0, 1]);
    const last = view.points[view.points.length - 1];
    const channels = last ? last.envelopes_v.length : 0;
    drawPlot("plot-envelopes", "legend-envelopes",
      Array.from({ length: channels }, (_, c) => channelLabel(c)),
      (p, c) => p.envelopes_v[c] * 1e6);
    drawPlot("plot-angle", "legend-angle", ["angle"], p => p.angle_deg);
  }
  requestAnimationFrame(draw);
}

function connect() {
  const socket = new WebSocket(`ws://${location.host}/ws`);
  const connection = document.getElementById("connection");
  socket.onopen = () => { connection.textContent = "connected"; };
  socket.onclose = () => {
    connection.textContent = "disconnected; retrying…";
    setTimeout(connect, 1000);
  };
  socket.onmessage = event => {
    const message = JSON.parse(event.data);
    if (message.type === "hello") {
      view.hello = message;
      view.points = [];
      buildStrip();
    } else if (message.type === "point" && view.hello) {
      onPoint(message);
    } else if (message.type === "quality" && view.hello) {
      onQuality(message);
    }
  };
}

connect();
requestAnimationFrame(draw);
