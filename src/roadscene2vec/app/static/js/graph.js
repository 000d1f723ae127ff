// Interactive scene graph of one frame (SVG): nodes placed by their ego-frame position, edges
// coloured by relation; hover a node for kind, position and velocity, click it to highlight its edges.
import { h } from "./api.js";

const NS = "http://www.w3.org/2000/svg";
const KIND_COLORS = { ego: "#1f6feb", car: "#f2a541", truck: "#b5651d", bus: "#9b59b6", motorcycle: "#e67e22",
  bicycle: "#16a085", pedestrian: "#e84393", light: "#f1c40f", sign: "#95a5a6", lane: "#dfe6e9", road: "#b2bec3" };

function svg(tag, attrs = {}) {
  const el = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, v);
  return el;
}

/** Fill colour of a pooling score between the frame's lowest and highest (YlOrRd, as rs2v explain). */
export function scoreColor(score, low = 0, high = 1) {
  const level = high - low <= 0 ? 0.5 : Math.max(0, Math.min(1, (score - low) / (high - low)));
  const t = 0.1 + 0.85 * level;
  const stops = [[255, 255, 204], [254, 178, 76], [240, 59, 32], [128, 0, 38]];
  const x = t * (stops.length - 1), i = Math.min(Math.floor(x), stops.length - 2), f = x - i;
  const c = stops[i].map((v, k) => Math.round(v + (stops[i + 1][k] - v) * f));
  return `rgb(${c.join(",")})`;
}

function layout(nodes, width, height) {
  const placed = nodes.filter((n) => n.x_m !== null && n.y_m !== null && n.kind !== "lane" && n.kind !== "road");
  const span = Math.max(20, ...placed.map((n) => Math.max(Math.abs(n.x_m), Math.abs(n.y_m) * 2)));
  const scale = Math.min((height - 80) / (2 * span), (width - 40) / (2 * span));
  const cx = width / 2, cy = (height + 40) / 2;
  const at = new Map();
  for (const n of placed) at.set(n.id, [cx - n.y_m * scale * 2, cy - n.x_m * scale]);
  const rest = nodes.filter((n) => !at.has(n.id));
  rest.forEach((n, i) => at.set(n.id, [30 + (i * (width - 60)) / Math.max(1, rest.length - 1 || 1), 22]));
  return at;
}

/** A graph view; call .show(frameGraph, scores) for each frame. */
export function createGraph(colors) {
  const root = h("div", { class: "graph" });
  const box = svg("svg", { viewBox: "0 0 640 420", preserveAspectRatio: "xMidYMid meet", role: "img" });
  const legend = h("div", { class: "legend" });
  const detail = h("div", { class: "muted", style: "font-size:12px;min-height:16px" });
  root.append(box, legend, detail);
  const tooltip = document.getElementById("tooltip");
  let selected = null;
  let current = null;

  function highlight() {
    if (!current) return;
    const idx = selected === null ? -1 : current.graph.nodes.findIndex((n) => n.id === selected);
    for (const el of box.querySelectorAll(".edge")) {
      const on = idx < 0 || +el.dataset.s === idx || +el.dataset.t === idx;
      el.classList.toggle("dim", !on); el.classList.toggle("hl", idx >= 0 && on);
    }
    for (const el of box.querySelectorAll(".node")) {
      const i = +el.dataset.i;
      const linked = idx < 0 || i === idx || current.graph.edges.some((e) => (e.source === idx && e.target === i) || (e.target === idx && e.source === i));
      el.classList.toggle("dim", !linked);
    }
    if (idx < 0) { detail.textContent = "Click a node to highlight its edges."; return; }
    const names = current.graph.nodes.map((n) => n.id);
    const mine = current.graph.edges.filter((e) => e.source === idx || e.target === idx);
    detail.textContent = `${selected}: ` + (mine.map((e) => `${names[e.source]} ${e.relation} ${names[e.target]}`).join(" · ") || "no edges");
  }

  function show(graph, scores = null) {
    current = { graph, scores };
    box.replaceChildren();
    const defs = svg("defs");
    box.append(defs);
    const at = layout(graph.nodes, 640, 420);
    const scored = scores ? Object.values(scores).filter((v) => v.kept && v.score !== null).map((v) => v.score) : [];
    const low = Math.min(...scored), high = Math.max(...scored);
    const used = new Map();
    const pairs = new Map();
    graph.edges.forEach((e, k) => {
      const a = at.get(graph.nodes[e.source].id), b = at.get(graph.nodes[e.target].id);
      const key = [Math.min(e.source, e.target), Math.max(e.source, e.target)].join("-");
      const nth = pairs.get(key) || 0; pairs.set(key, nth + 1);
      const color = e.color || colors[e.relation] || "gray";
      used.set(e.relation, color);
      const mx = (a[0] + b[0]) / 2, my = (a[1] + b[1]) / 2, dx = b[0] - a[0], dy = b[1] - a[1];
      const len = Math.hypot(dx, dy) || 1, bend = (nth % 2 ? -1 : 1) * (12 + 10 * Math.floor(nth / 2));
      const path = svg("path", { d: `M${a[0]},${a[1]} Q${mx - (dy / len) * bend},${my + (dx / len) * bend} ${b[0]},${b[1]}`,
        fill: "none", stroke: color, "stroke-width": 1.4, class: "edge", "data-s": e.source, "data-t": e.target,
        "data-relation": e.relation, "marker-end": `url(#arrow-${k})` });
      const marker = svg("marker", { id: `arrow-${k}`, viewBox: "0 0 10 10", refX: 16, refY: 5, markerWidth: 6, markerHeight: 6, orient: "auto-start-reverse" });
      marker.append(svg("path", { d: "M0,0 L10,5 L0,10 z", fill: color }));
      defs.append(marker);
      const title = svg("title"); title.textContent = `${graph.nodes[e.source].id} ${e.relation} ${graph.nodes[e.target].id}`;
      path.append(title);
      box.append(path);
    });
    graph.nodes.forEach((n, i) => {
      const [x, y] = at.get(n.id);
      const s = scores ? scores[n.id] : null;
      const g = svg("g", { class: "node" + (s && s.kept && s.score !== null ? " kept" : ""), "data-i": i, "data-id": n.id,
        transform: `translate(${x},${y})` });
      const fill = scores ? (s && s.kept && s.score !== null ? scoreColor(s.score, low, high) : "#d0d4d9") : (KIND_COLORS[n.kind] || "#ccc");
      g.append(svg("circle", { r: n.kind === "ego" ? 11 : 9, fill }));
      const label = svg("text", { x: 12, y: 4 }); label.textContent = n.id; g.append(label);
      g.addEventListener("mouseenter", (ev) => {
        const f = (v, unit) => (v === null ? "–" : `${v.toFixed(1)} ${unit}`);
        let text = `${n.id} (${n.kind})\nposition: x ${f(n.x_m, "m")}, y ${f(n.y_m, "m")}\n`
          + `velocity (rel. ego): ${f(n.vx_mps, "m/s")}, ${f(n.vy_mps, "m/s")}\ndistance: ${f(n.distance_m, "m")}`;
        if (scores) text += `\npooling score: ${s && s.score !== null ? s.score.toFixed(3) : "–"} (${s && s.kept && s.score !== null ? "kept" : "dropped"})`;
        tooltip.textContent = text; tooltip.hidden = false;
        tooltip.style.left = `${ev.clientX + 14}px`; tooltip.style.top = `${ev.clientY + 10}px`;
      });
      g.addEventListener("mouseleave", () => { tooltip.hidden = true; });
      g.addEventListener("click", () => { selected = selected === n.id ? null : n.id; highlight(); });
      box.append(g);
    });
    if (selected !== null && !graph.nodes.some((n) => n.id === selected)) selected = null;
    legend.replaceChildren(...[...used].map(([rel, color]) => h("span", {}, h("i", { style: `background:${color}` }), rel)));
    if (scores) legend.append(h("span", { class: "muted" }, "nodes: pooling score, frame's lowest (pale) to highest (red); grey: dropped"));
    highlight();
  }

  function message(text) { current = null; box.replaceChildren(); legend.replaceChildren(); detail.textContent = text; }
  return { el: root, show, message };
}
