// mm5 lab: the page's script.  It only renders the session's snapshot
// (GET /api/state) and sends the user's commands (POST /api/command); every
// decision about the machine is made by the server's session.
"use strict";

const MOTORS = ["base", "shoulder", "elbow", "wrist right", "wrist left", "hand"];
const REGS = [["AF", "AF'"], ["BC", "BC'"], ["DE", "DE'"], ["HL", "HL'"],
              ["IX", "IY"], ["SP", "PC"], ["I", "R"], ["WZ", null]];
const SVGNS = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
const hex = (v, n) => v.toString(16).toUpperCase().padStart(n, "0");

let state = null;          // the last snapshot
let generation = null;     // the listing's generation
let running = false;       // a run in slices is in progress in this tab
let stopWanted = false;

// The run's secret from the URL mm5 lab printed; the server refuses any API
// call without it (so no other local process or site can drive the session).
const TOKEN = new URLSearchParams(location.search).get("token") || "";

async function api(path, body) {
  const headers = {"X-MM5-Token": TOKEN};
  const options = body === undefined ? {headers} :
    {method: "POST", headers: {...headers, "Content-Type": "application/json"},
     body: JSON.stringify(body)};
  const response = await fetch(path, options);
  const value = await response.json();
  if (!response.ok) throw new Error(value.error || response.statusText);
  return value;
}

function showError(message) {
  const box = $("error");
  box.textContent = message || "";
  box.hidden = !message;
}

async function command(body) {
  try {
    const snap = await api("/api/command", body);
    showError("");
    await render(snap);
    return snap;
  } catch (err) {
    showError(err.message);
    return null;
  }
}

// ---------------------------------------------------------------- listing
async function loadListing() {
  const listing = await api("/api/listing");
  generation = listing.generation;
  const box = $("listing");
  box.textContent = "";
  for (const line of listing.lines) {
    const div = document.createElement("div");
    div.className = "line" + (line.code ? " code" : "");
    div.dataset.index = line.index;
    if (line.address !== null) div.dataset.address = line.address;
    const cell = (cls, text) => {
      const span = document.createElement("span");
      span.className = cls;
      span.textContent = text;
      div.appendChild(span);
    };
    cell("gut", "");
    cell("addr", line.address === null ? "" : hex(line.address, 4));
    cell("obj", line.bytes.slice(0, 12));
    cell("no", line.line_no === null ? "" : String(line.line_no));
    cell("src", line.source);
    if (line.code) div.addEventListener("click", () => command({op: "toggle", line: line.index}));
    box.appendChild(div);
  }
  $("title").textContent = listing.title;
}

function renderListing(snap) {
  const bps = new Set(snap.breakpoints);
  let current = null;
  for (const div of $("listing").children) {
    const address = div.dataset.address === undefined ? null : Number(div.dataset.address);
    div.classList.toggle("bp", div.classList.contains("code") && bps.has(address));
    const here = Number(div.dataset.index) === snap.line;
    div.classList.toggle("current", here);
    if (here) current = div;
  }
  if (current) {
    const box = $("listing");
    const top = current.offsetTop - box.offsetTop;
    if (top < box.scrollTop + 20 || top > box.scrollTop + box.clientHeight - 40) {
      box.scrollTop = Math.max(0, top - box.clientHeight / 3);
    }
  }
}

// ---------------------------------------------------------------- CPU side
function renderRegisters(snap) {
  const table = $("registers");
  table.textContent = "";
  const changed = new Set(snap.changed);
  for (const row of REGS) {
    const tr = document.createElement("tr");
    for (const name of row) {
      const tdName = document.createElement("td");
      const tdValue = document.createElement("td");
      if (name) {
        const width = (name === "I" || name === "R") ? 2 : 4;
        tdName.textContent = name;
        tdName.className = "name";
        tdValue.textContent = hex(snap.registers[name], width);
        tdValue.id = "reg-" + name.replace("'", "_");
        if (changed.has(name)) tdValue.className = "changed";
      }
      tr.append(tdName, tdValue);
    }
    table.appendChild(tr);
  }
  const flags = $("flags");
  flags.textContent = "";
  for (const [name, bit] of Object.entries(snap.flags)) {
    const span = document.createElement("span");
    span.textContent = name;
    if (bit) span.className = "set";
    flags.appendChild(span);
  }
}

function renderMemory(snap) {
  const box = $("memory");
  box.textContent = "";
  for (const w of snap.memory) {
    const div = document.createElement("div");
    div.className = "mem";
    let html = `${w.register.padEnd(2)} ${hex(w.at, 4)}:`;
    for (let row = 0; row < w.bytes.length; row += 8) {
      html += `\n  ${hex((w.base + row) & 0xFFFF, 4)} `;
      for (let i = row; i < row + 8 && i < w.bytes.length; i++) {
        const text = hex(w.bytes[i], 2);
        html += ((w.base + i) & 0xFFFF) === w.at ? ` <b>${text}</b>` : ` ${text}`;
      }
    }
    div.innerHTML = html;
    box.appendChild(div);
  }
}

function renderInstruction(snap) {
  const box = $("instruction");
  const d = snap.instruction;
  if (!d) { box.textContent = "(nothing executed yet)"; return; }
  const t = d.tstates_taken === null ? `${d.tstates} T` : `${d.tstates_taken}/${d.tstates} T`;
  let text = `${hex(d.address, 4)}  ${d.bytes.padEnd(8)} ${d.text}   ; ${t}` +
             (d.label ? `  (${d.label})` : "") + `\nstarted at T=${d.start_tstate}`;
  for (const io of d.io) text += `\nOUT ${io.port} <- ${hex(io.value, 2)}H at T=${io.tstate} (${io.what})`;
  box.textContent = text;
  if (d.cycles) {
    const table = document.createElement("table");
    table.id = "cycles";
    table.innerHTML = "<tr><th>T</th><th>addr</th><th>data</th><th>pins</th></tr>";
    for (const c of d.cycles) {
      const tr = document.createElement("tr");
      if (c.pins.includes("i") || c.pins.includes("w")) tr.className = "strobe";
      for (const v of [String(c.t), hex(c.address, 4), c.data === null ? "--" : hex(c.data, 2), c.pins]) {
        const td = document.createElement("td");
        td.textContent = v;
        tr.appendChild(td);
      }
      table.appendChild(tr);
    }
    box.appendChild(table);
    const note = document.createElement("div");
    note.className = "note";
    note.textContent = d.cycles_note;
    box.appendChild(note);
  } else {
    const note = document.createElement("div");
    note.className = "note";
    note.textContent = d.cycles_note;
    box.appendChild(note);
  }
}

// ---------------------------------------------------------------- arm side
function renderLamps(snap) {
  const box = $("lamps");
  if (box.children.length !== 6) {
    box.textContent = "";
    MOTORS.forEach((name, m) => {
      const div = document.createElement("div");
      div.className = "motor";
      div.innerHTML = `<div>${name}</div>` +
        [0, 1, 2, 3].map((w) => `<span class="lamp" data-motor="${m}" data-winding="${w + 1}" title="winding ${w + 1}"></span>`).join("") +
        `<div class="pat"></div>`;
      box.appendChild(div);
    });
  }
  snap.latches.forEach((latch, m) => {
    const div = box.children[m];
    div.querySelectorAll(".lamp").forEach((lamp, w) => lamp.classList.toggle("on", Boolean(latch.energised & (1 << w))));
    div.querySelector(".pat").textContent = `latch ${hex(latch.pattern, 2)}H`;
  });
}

function svg(tag, attrs, parent) {
  const el = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, v);
  if (parent) parent.appendChild(el);
  return el;
}

// light lines every 5 inches
function grid(el, x0, x1, y0, y1) {
  for (let x = Math.ceil(x0 / 5) * 5; x <= x1; x += 5) {
    svg("line", {x1: x, y1: y0, x2: x, y2: y1, stroke: "#eee", "stroke-width": 0.06}, el);
  }
  for (let y = Math.ceil(y0 / 5) * 5; y <= y1; y += 5) {
    svg("line", {x1: x0, y1: y, x2: x1, y2: y, stroke: "#eee", "stroke-width": 0.06}, el);
  }
}

// upper arm, forearm and hand in their own colours over the outline
function segments(el, pts) {
  const colours = ["#546e7a", "#78909c", "#8e24aa"];
  for (let i = 0; i < 3; i++) {
    svg("line", {x1: pts[i][0], y1: pts[i][1], x2: pts[i + 1][0], y2: pts[i + 1][1],
                 stroke: colours[i], "stroke-width": 0.45, "stroke-linecap": "round"}, el);
  }
}

function renderArm(snap) {
  const arm = snap.arm;
  const side = $("arm-side");
  side.textContent = "";
  grid(side, -3, 17, -17.5, 1);
  svg("line", {x1: -3, y1: 0, x2: 17, y2: 0, stroke: "#8d6e63", "stroke-width": 0.25}, side);
  svg("rect", {x: -1.5, y: -arm.shoulder_height_in, width: 3, height: arm.shoulder_height_in,
               fill: "#cfd8dc", stroke: "#607d8b", "stroke-width": 0.1}, side);
  for (const box of snap.world) {   // the box's extent along the arm's plane
    svg("rect", {x: box.r[0], y: -box.top, width: box.r[1] - box.r[0], height: box.top - box.z,
                 fill: box.held ? "#ffe0b2" : "#d7ccc8", stroke: "#795548", "stroke-width": 0.08,
                 class: "box"}, side);
  }
  const points = arm.side.map(([r, z]) => `${r},${-z}`).join(" ");
  svg("polyline", {id: "side-arm", points, fill: "none", stroke: "#37474f", "stroke-width": 0.6,
                   "stroke-linejoin": "round", "stroke-linecap": "round"}, side);
  segments(side, arm.side.map(([r, z]) => [r, -z]));
  arm.side.forEach(([r, z], i) => svg("circle", {cx: r, cy: -z, r: i === 3 ? 0.35 : 0.5,
                                               fill: i === 3 ? "#e53935" : "#ffb300"}, side));
  svg("text", {x: -2.7, y: -16.3, "font-size": 1.0, fill: "#777"}, side).textContent = "side-on: r, z (inches, grid 5 in)";

  const top = $("arm-top");
  top.textContent = "";
  grid(top, -3, 17, -9.25, 9.25);
  svg("circle", {cx: 0, cy: 0, r: 1.8, fill: "#cfd8dc", stroke: "#607d8b", "stroke-width": 0.1}, top);
  for (const box of snap.world) {
    svg("polygon", {points: box.corners.map(([x, y]) => `${x},${-y}`).join(" "),
                    fill: box.held ? "#ffe0b2" : "#d7ccc8", stroke: "#795548", "stroke-width": 0.08,
                    class: "box"}, top);
    svg("text", {x: box.corners[1][0], y: -box.corners[1][1] - 0.2, "font-size": 0.8, fill: "#795548"}, top)
      .textContent = box.name;
  }
  const tp = arm.top.map(([x, y]) => `${x},${-y}`).join(" ");
  svg("polyline", {id: "top-arm", points: tp, fill: "none", stroke: "#37474f", "stroke-width": 0.6,
                   "stroke-linejoin": "round", "stroke-linecap": "round"}, top);
  segments(top, arm.top.map(([x, y]) => [x, -y]));
  // the fingers: the opening across the hand, seen from above
  const [wx, wy] = arm.top[2], [tx, ty] = arm.top[3];
  const t1 = arm.base_deg * Math.PI / 180;
  const half = arm.hand_opening_in / 2;
  const nx = -Math.sin(t1) * half, ny = Math.cos(t1) * half;
  for (const s of [1, -1]) {
    svg("line", {x1: wx + s * nx, y1: -(wy + s * ny), x2: tx + s * nx, y2: -(ty + s * ny),
                 stroke: "#e53935", "stroke-width": 0.3}, top);
  }
  svg("text", {x: -2.7, y: -8.1, "font-size": 1.0, fill: "#777"}, top).textContent = "from above: x forward, y left";
  const a = arm.joint_angles_deg.map((v) => v.toFixed(2));
  const f = arm.fingertip_in.map((v) => v.toFixed(3));
  $("arm-text").textContent = `theta1..5 ${a.join(" ")} deg  hand ${arm.hand_opening_in.toFixed(3)} in\n` +
    `fingertip x ${f[0]} y ${f[1]} z ${f[2]} in   steps ${arm.positions.join(",")}`;
}

function renderTimeline(snap) {
  const tl = snap.timeline;
  const box = $("timeline");
  box.textContent = "";
  const W = 600, left = 70, right = 8, rowH = 26, topPad = 8;
  const toMs = (t) => (t - tl.origin) / tl.clock_hz * 1000;
  const last = tl.events.length ? tl.events[tl.events.length - 1][0] : tl.origin;
  const endMs = Math.max(toMs(Math.max(tl.now, last)), 1);
  const x = (ms) => left + (W - left - right) * ms / endMs;
  MOTORS.forEach((name, m) => {
    const y = topPad + m * rowH;
    svg("line", {x1: left, y1: y + rowH - 4, x2: W - right, y2: y + rowH - 4, stroke: "#ddd"}, box);
    svg("text", {x: 4, y: y + rowH - 8, "font-size": 10, fill: "#555"}, box).textContent = name;
  });
  const lastPeriod = {};
  let lastLabelX = {};
  for (const [t, m, period, lost] of tl.events) {
    const y = topPad + m * rowH;
    const px = x(toMs(t));
    svg("line", {x1: px, y1: y + 8, x2: px, y2: y + rowH - 4, stroke: lost ? "#c62828" : "#263238",
                 "stroke-width": 1.2, class: "tick"}, box);
    if (period !== null && period !== lastPeriod[m] && px - (lastLabelX[m] ?? -99) > 45) {
      const ms = period / tl.clock_hz * 1000;
      svg("text", {x: px - 2, y: y + 7, "font-size": 8, fill: "#1565c0", "text-anchor": "end",
                   class: "period"}, box).textContent = `${ms.toFixed(2)} ms`;
      lastPeriod[m] = period;
      lastLabelX[m] = px;
    }
  }
  const nowX = x(toMs(tl.now));
  svg("line", {x1: nowX, y1: 2, x2: nowX, y2: topPad + 6 * rowH, stroke: "#ef6c00", "stroke-dasharray": "3 2"}, box);
  svg("text", {x: left, y: 186, "font-size": 9, fill: "#777"}, box).textContent = "0 ms";
  svg("text", {x: W - right, y: 186, "font-size": 9, fill: "#777", "text-anchor": "end"}, box)
    .textContent = `${endMs.toFixed(2)} ms after STEP's first T-state`;
}

// ---------------------------------------------------------------- everything
async function render(snap) {
  if (snap.unchanged) return;
  if (snap.generation !== generation) await loadListing();
  state = snap;
  renderListing(snap);
  renderRegisters(snap);
  renderMemory(snap);
  renderInstruction(snap);
  renderLamps(snap);
  renderArm(snap);
  renderTimeline(snap);
  $("screen").textContent = snap.screen.join("\n");
  $("clock-t").textContent = String(snap.clock.tstates);
  $("clock-ms").textContent = snap.clock.ms.toFixed(3);
  const sw = snap.clock.stopwatch;
  $("stopwatch").textContent = sw ? ` \u0394 ${sw.tstates} T = ${sw.ms.toFixed(3)} ms` : "";
  $("stop-text").textContent = snap.stop ? snap.stop.text : `ready at ${snap.where}`;
  document.body.dataset.version = snap.version;
}

async function runSlices(body) {
  if (running) return;
  running = true;
  stopWanted = false;
  document.body.classList.add("running");
  try {
    for (;;) {
      const snap = await command(body);
      if (!snap || !snap.stop || snap.stop.reason !== "budget" || stopWanted) break;
    }
  } finally {
    running = false;
    document.body.classList.remove("running");
  }
}

async function poll() {
  if (!running) {
    try {
      await render(await api("/api/state" + (state ? `?since=${state.version}` : "")));
    } catch (err) { /* the server is gone or busy: try again */ }
  }
  setTimeout(poll, 700);
}

function wire() {
  $("btn-step").onclick = () => command({op: "step"});
  $("btn-over").onclick = () => command({op: "over"});
  $("btn-out").onclick = () => command({op: "out"});
  $("btn-run").onclick = () => runSlices({op: "run"});
  $("btn-stop").onclick = () => { stopWanted = true; };
  $("btn-runto").onclick = () => runSlices({op: "run_to", address: $("runto-addr").value});
  $("btn-reset").onclick = () => command({op: "reset"});
  $("load-step").onsubmit = (ev) => {
    ev.preventDefault();
    command({op: "load", kind: "step", delay: $("step-d").value, joints: $("step-j").value});
  };
  $("btn-source").onclick = () => $("source-dialog").showModal();
  $("source-dialog").addEventListener("close", () => {
    if ($("source-dialog").returnValue === "load") {
      command({op: "load", kind: "source", text: $("source-text").value});
    }
  });
  $("btn-basic").onclick = () => command({op: "load", kind: "basic"});
  document.addEventListener("keydown", (ev) => {
    if (ev.target.tagName === "INPUT" || ev.target.tagName === "TEXTAREA") return;
    if (ev.key === "F7") { ev.preventDefault(); command({op: "step"}); }
    if (ev.key === "F8") { ev.preventDefault(); command({op: "over"}); }
    if (ev.key === "F5") { ev.preventDefault(); runSlices({op: "run"}); }
  });
}

wire();
poll();
