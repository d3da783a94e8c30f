// tether replay: plays a mission's event log (embedded below as JSON) in an SVG map.
// Self-contained: no network, works from file://. docs/replay.md describes the page and its
// URL fragment hooks (#t=SECONDS, #t=end, #play, #speed=N, #selftest).
"use strict";
(function () {
  const errors = [];
  window.addEventListener("error", (e) => errors.push(String(e.message || e)));
  const D = JSON.parse(document.getElementById("mission").textContent);
  const F = D.frames;
  const N = F.t.length;
  const end = D.end;
  const SVGNS = "http://www.w3.org/2000/svg";
  const $ = (id) => document.getElementById(id);
  const el = (name, attrs, parent) => {
    const e = document.createElementNS(SVGNS, name);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    if (parent) parent.appendChild(e);
    return e;
  };
  const MODES = ["flying", "processing", "landed"];

  // --- Geometry: world metres, y up; the SVG group flips y. ---
  let [x0, y0, x1, y1] = [D.depot[0], D.depot[1], D.depot[0], D.depot[1]];
  const grow = (x, y) => { x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y); };
  D.targets.forEach((p) => grow(p[0], p[1]));
  for (let i = 0; i < N; i++) { grow(F.ux[i], F.uy[i]); grow(F.gx[i], F.gy[i]); }
  const span = Math.max(x1 - x0, y1 - y0, 1);
  const pad = 0.06 * span;
  const map = $("map");
  map.setAttribute("viewBox", `${x0 - pad} ${-(y1 + pad)} ${x1 - x0 + 2 * pad} ${y1 - y0 + 2 * pad}`);
  const world = el("g", { transform: "scale(1,-1)" }, map);
  const u = span / 100; // one hundredth of the map: the unit of marks
  const rT = Math.min(2.2, Math.max(1.0, 14 / Math.sqrt(Math.max(D.targets.length, 1)))) * u;

  // Full paths, faint; the flown part drawn over them as time passes.
  const pts = (xs, ys, n) => { let s = ""; for (let i = 0; i < n; i++) s += xs[i].toFixed(2) + "," + ys[i].toFixed(2) + " "; return s; };
  el("polyline", { points: pts(F.gx, F.gy, N), fill: "none", stroke: "#2a9d3a", "stroke-opacity": 0.15, "stroke-width": 0.25 * u }, world);
  el("polyline", { points: pts(F.ux, F.uy, N), fill: "none", stroke: "#f07f0e", "stroke-opacity": 0.15, "stroke-width": 0.25 * u }, world);
  // The flown part: the whole path, revealed up to the clock by its dash (constant work per
  // frame, however long the log).
  const cumulative = (xs, ys) => { const c = new Float64Array(N); for (let i = 1; i < N; i++) c[i] = c[i - 1] + Math.hypot(xs[i] - xs[i - 1], ys[i] - ys[i - 1]); return c; };
  const ugvLen = cumulative(F.gx, F.gy), uavLen = cumulative(F.ux, F.uy);
  const ugvTrail = el("polyline", { points: pts(F.gx, F.gy, N), fill: "none", stroke: "#2a9d3a", "stroke-width": 0.35 * u, "stroke-linejoin": "round" }, world);
  const uavTrail = el("polyline", { points: pts(F.ux, F.uy, N), fill: "none", stroke: "#f07f0e", "stroke-width": 0.35 * u, "stroke-linejoin": "round" }, world);
  const reveal = (line, cum, i, s) => {
    const j = Math.min(i + 1, N - 1);
    const flown = cum[i] + (cum[j] - cum[i]) * s;
    line.setAttribute("stroke-dasharray", `${flown.toFixed(3)} ${(cum[N - 1] + 1).toFixed(3)}`);
  };
  const reach = el("circle", { r: 0, fill: "#2a9d3a", "fill-opacity": 0.07, stroke: "#2a9d3a", "stroke-opacity": 0.6, "stroke-width": 0.2 * u, "stroke-dasharray": `${0.5 * u} ${0.6 * u}` }, world);
  el("rect", { x: D.depot[0] - 1.2 * u, y: D.depot[1] - 1.2 * u, width: 2.4 * u, height: 2.4 * u, fill: "#222" }, world);

  // Targets with their numbers (text is drawn unflipped).
  const STATE_FILL = { pending: "#f4b6b6", processing: "#ff9f1c", done: "#d62728", deferred: "#8e6bbf", abandoned: "#333", unserviceable: "#9a9a9a" };
  const targetDots = D.targets.map((p, i) => {
    const c = el("circle", { cx: p[0], cy: p[1], r: rT, fill: STATE_FILL.pending, stroke: "#7a1010", "stroke-width": 0.15 * u }, world);
    const t = el("text", { x: p[0], y: -p[1] + 0.38 * rT, "font-size": rT * (i >= 10 ? 0.95 : 1.1), "text-anchor": "middle", fill: "white", "font-weight": "bold" }, map);
    t.textContent = i;
    return c;
  });
  const rhombus = (r) => `0,${r} ${r},0 0,${-r} ${-r},0`;
  const planned = el("polygon", { points: rhombus(1.6 * u), fill: "none", stroke: "#1f5fbf", "stroke-width": 0.3 * u, "stroke-dasharray": `${0.5 * u} ${0.4 * u}` }, world);
  const siteLink = el("line", { stroke: "#1f5fbf", "stroke-width": 0.2 * u, "stroke-dasharray": `${0.3 * u} ${0.5 * u}` }, world);
  const site = el("polygon", { points: rhombus(1.6 * u), fill: "#1f5fbf", stroke: "#0d3a80", "stroke-width": 0.2 * u }, world);
  const ugv = el("g", {}, world);
  el("rect", { x: -1.4 * u, y: -0.9 * u, width: 2.8 * u, height: 1.8 * u, fill: "#2a9d3a", stroke: "#135c20", "stroke-width": 0.2 * u }, ugv);
  el("line", { x1: 0, y1: 0, x2: 2.2 * u, y2: 0, stroke: "#135c20", "stroke-width": 0.35 * u }, ugv);
  const uav = el("g", {}, world);
  el("polygon", { points: `${1.6 * u},0 ${-1.1 * u},${1.1 * u} ${-0.5 * u},0 ${-1.1 * u},${-1.1 * u}`, fill: "#f07f0e", stroke: "#8a4300", "stroke-width": 0.2 * u }, uav);

  // --- Timelines from the events (every event kept; the list shows them all). ---
  const T = D.targets.length;
  const timeline = D.targets.map(() => [[0, "pending"]]);
  const sites = []; // [t, x, y, segment]
  const plans = []; // [t, {segment: [x, y]}]
  const E = D.events;
  let doneSoFar = new Array(T).fill(false);
  for (const [t, kind, f] of E) {
    const push = (i, s) => { if (i >= 0 && i < T) timeline[i].push([t, s]); };
    if (kind === "processing_start") push(f.target, "processing");
    else if (kind === "processing_done") { push(f.target, "done"); doneSoFar[f.target] = true; }
    else if (kind === "processing_abandoned") push(f.target, "abandoned");
    else if (kind === "target_deferred" && !doneSoFar[f.target]) push(f.target, "deferred");
    else if (kind === "target_unserviceable") push(f.target, "unserviceable");
    else if (kind === "site_update") sites.push([t, f.x, f.y, f.segment]);
    else if (kind === "plan") { const m = {}; for (const s of f.segments) m[s.segment] = s.end; plans.push([t, m]); }
  }
  // The last entry with time <= t (entries in time order); -1 if none.
  const at = (arr, t, key) => { let lo = 0, hi = arr.length; while (lo < hi) { const m = (lo + hi) >> 1; if (key(arr[m]) <= t) lo = m + 1; else hi = m; } return lo - 1; };
  const frameAt = (t) => Math.max(0, at(F.t, t, (x) => x));

  // --- The event list. ---
  const list = $("events");
  const items = E.map(([t, kind, f], i) => {
    const li = document.createElement("li");
    const num = (v) => (typeof v === "number" ? (Number.isInteger(v) ? v : v.toFixed(2)) : v);
    const where = "x" in f && "y" in f ? [`at (${num(f.x)}, ${num(f.y)})`] : [];
    const detail = where.concat(Object.entries(f)
      .filter(([k]) => !["segments", "costs", "x", "y"].includes(k))
      .map(([k, v]) => `${k} ${num(v)}`)).join(", ");
    li.innerHTML = `<span class="t">${t.toFixed(2)}</span><span class="k"></span> <span class="d"></span>`;
    li.querySelector(".k").textContent = kind;
    li.querySelector(".d").textContent = kind === "plan" ? `${f.segments.length} segments` : detail;
    li.dataset.i = i;
    li.addEventListener("click", () => { pause(); seek(t); });
    return li;
  });
  // Consecutive backtrack site updates a tick apart form one episode; folding hides all but its first.
  const folded = E.map(([t, kind, f], i) => {
    if (kind !== "site_update" || f.reason !== "backtrack" || i === 0) return false;
    for (let j = i - 1; j >= 0; j--) {
      const [tj, kj, fj] = E[j];
      if (t - tj > 1.5 * D.dt) return false;
      if (kj === "site_update") return fj.reason === "backtrack";
    }
    return false;
  });
  const frag = document.createDocumentFragment();
  items.forEach((li) => frag.appendChild(li));
  list.appendChild(frag);
  $("evcount").textContent = `(${E.length})`;
  $("hideticks").addEventListener("change", (e) => {
    items.forEach((li, i) => { li.style.display = e.target.checked && folded[i] ? "none" : ""; });
  });

  $("title").textContent = `${D.scenario} — policy ${D.policy}`;
  $("subtitle").textContent = `${T} targets · ${D.status || "unfinished log"}${D.reason ? ": " + D.reason : ""} · ends at t = ${end.toFixed(2)} s · dt ${D.dt} s · ${D.ticks} ticks (${N} drawn)`;

  // --- State at time t. ---
  let clock = 0, playing = false, lastEvent = -1;
  const burn = D.uav_speed * D.fuel_per_metre;
  const lerp = (a, b, s) => a + (b - a) * s;
  function draw(t) {
    const i = frameAt(t), j = Math.min(i + 1, N - 1);
    const s = j > i && F.t[j] > F.t[i] ? Math.min(1, Math.max(0, (t - F.t[i]) / (F.t[j] - F.t[i]))) : 0;
    const ux = lerp(F.ux[i], F.ux[j], s), uy = lerp(F.uy[i], F.uy[j], s);
    const gx = lerp(F.gx[i], F.gx[j], s), gy = lerp(F.gy[i], F.gy[j], s);
    const fuel = lerp(F.fuel[i], F.fuel[j], s);
    const mode = MODES[F.mode[i]];
    const dx = F.ux[j] - F.ux[i], dy = F.uy[j] - F.uy[i];
    const heading = Math.hypot(dx, dy) > 1e-9 ? Math.atan2(dy, dx) : (uav.heading || 0);
    uav.heading = heading;
    uav.setAttribute("transform", `translate(${ux},${uy}) rotate(${heading * 180 / Math.PI})`);
    ugv.setAttribute("transform", `translate(${gx},${gy}) rotate(${F.gh[i] * 180 / Math.PI})`);
    reveal(uavTrail, uavLen, i, s);
    reveal(ugvTrail, ugvLen, i, s);
    const r = D.ugv_speed * Math.max(0, fuel - D.reserve) / burn;
    reach.setAttribute("cx", gx); reach.setAttribute("cy", gy); reach.setAttribute("r", r);
    const frac = Math.max(0, fuel / D.fuel_capacity);
    $("fuelbar").firstElementChild.style.width = (100 * frac).toFixed(1) + "%";
    $("fuelbar").classList.toggle("low", frac < 0.2);
    $("fuel").textContent = `${fuel.toFixed(1)} / ${D.fuel_capacity} fuel units`;
    $("mode").textContent = mode;
    // The site in force and where the plan had it.
    const k = at(sites, t, (x) => x[0]);
    if (k >= 0) {
      const [, sx, sy, seg] = sites[k];
      site.setAttribute("transform", `translate(${sx},${sy})`);
      site.style.display = "";
      const p = at(plans, t, (x) => x[0]);
      const pe = p >= 0 ? plans[p][1][seg] : null;
      if (pe) {
        planned.setAttribute("transform", `translate(${pe[0]},${pe[1]})`);
        planned.style.display = "";
        siteLink.setAttribute("x1", pe[0]); siteLink.setAttribute("y1", pe[1]);
        siteLink.setAttribute("x2", sx); siteLink.setAttribute("y2", sy);
        siteLink.style.display = "";
      } else { planned.style.display = "none"; siteLink.style.display = "none"; }
      $("site").textContent = `segment ${seg} at (${sx.toFixed(2)}, ${sy.toFixed(2)})` + (pe ? ` · planned (${pe[0].toFixed(2)}, ${pe[1].toFixed(2)})` : "");
    } else { site.style.display = "none"; planned.style.display = "none"; siteLink.style.display = "none"; $("site").textContent = "none yet"; }
    // Targets.
    const counts = {};
    for (let q = 0; q < T; q++) {
      const tl = timeline[q];
      const st = tl[Math.max(0, at(tl, t, (x) => x[0]))][1];
      counts[st] = (counts[st] || 0) + 1;
      targetDots[q].setAttribute("fill", STATE_FILL[st]);
      targetDots[q].dataset.state = st;
    }
    $("counts").textContent = Object.entries(counts).map(([k2, v]) => `${v} ${k2}`).join(" · ");
    // Events so far.
    const e = at(E, t, (x) => x[0]);
    if (e !== lastEvent) {
      const lo = Math.min(e, lastEvent), hi = Math.max(e, lastEvent);
      for (let q = Math.max(lo, 0); q <= hi; q++) items[q].classList.toggle("past", q <= e);
      if (lastEvent >= 0) items[lastEvent].classList.remove("now");
      if (e >= 0) { items[e].classList.add("now"); if (playing || seeking) items[e].scrollIntoView({ block: "nearest" }); }
      lastEvent = e;
    }
    $("clock").textContent = `t = ${t.toFixed(1)} s of ${end.toFixed(1)} s`;
    $("scrub").value = (1000 * t / Math.max(end, 1e-9)).toString();
    window.tetherReplay.clock = t;
    return counts;
  }
  let seeking = false;
  function seek(t) { clock = Math.min(Math.max(t, 0), end); seeking = true; draw(clock); seeking = false; }

  // --- Playback: a timer, not requestAnimationFrame, so it also runs in a headless browser. ---
  let timer = null, wall = 0;
  function tick() {
    const now = performance.now();
    const speed = Number($("speed").value);
    clock = Math.min(end, clock + (now - wall) / 1000 * speed);
    wall = now;
    draw(clock);
    if (clock >= end) pause();
  }
  function play() { if (clock >= end) clock = 0; playing = true; wall = performance.now(); $("play").textContent = "Pause"; timer = setInterval(tick, 30); }
  function pause() { playing = false; $("play").textContent = "Play"; if (timer) clearInterval(timer); timer = null; }
  $("play").addEventListener("click", () => (playing ? pause() : play()));
  $("scrub").addEventListener("input", (e) => { seek(Number(e.target.value) / 1000 * end); });
  document.addEventListener("keydown", (e) => { if (e.key === " " && e.target.tagName !== "SELECT") { e.preventDefault(); $("play").click(); } });

  window.tetherReplay = { clock: 0, seek, play, pause, errors, end, targets: T, events: E.length };
  draw(0);

  // --- URL fragment hooks: #t=SECONDS or #t=end, #speed=N, #play, #selftest. ---
  const hash = new URLSearchParams(location.hash.slice(1));
  if (hash.has("speed")) $("speed").value = hash.get("speed");
  if (hash.has("t")) seek(hash.get("t") === "end" ? end : Number(hash.get("t")));
  if (hash.has("play")) play();
  if (hash.has("selftest")) {
    // Press play, let it run, then scrub to the end and click an event: the page reports what
    // it saw in <pre id="selftest"> for a headless browser's --dump-dom.
    const t0 = clock;
    $("play").click();
    setTimeout(() => {
      const t1 = clock;
      $("play").click();
      const scrub = $("scrub");
      scrub.value = "1000";
      scrub.dispatchEvent(new Event("input"));
      const states = {};
      targetDots.forEach((c) => { states[c.dataset.state] = (states[c.dataset.state] || 0) + 1; });
      const atEnd = clock;
      const pick = Math.floor(items.length / 2);
      items[pick].click();
      const jumped = clock;
      $("selftest").textContent = JSON.stringify({
        errors, t0, t1, advanced: t1 > t0, end, at_end: atEnd, states, targets: T,
        events: E.length, listed: items.length, jump_to: E[pick][0], jumped,
      });
    }, 1500);
  }
})();
