// Timeline under the player: clip label, injected events, collision frame, trim, cursor; with a
// model also the probability per frame and the temporal attention as a bar.
import { h } from "./api.js";

const NS = "http://www.w3.org/2000/svg";
const W = 1000;

function svg(tag, attrs = {}, text = null) {
  const el = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, v);
  if (text !== null) el.textContent = text;
  return el;
}

/** A timeline for `clip` (the /api/clips/ID answer); onSeek(position) when clicked. */
export function createTimeline(clip, onSeek) {
  const frames = clip.frame_list.map((f) => f.frame);
  const n = frames.length;
  const x = (pos) => 20 + ((W - 40) * (n > 1 ? pos / (n - 1) : 0.5));
  const posOf = (frame) => { const i = frames.indexOf(frame); return i >= 0 ? i : null; };
  const root = h("div", { class: "timeline panel" });
  const box = svg("svg", { viewBox: `0 0 ${W} 96`, preserveAspectRatio: "none", height: 96, "data-testid": "timeline" });
  root.append(box);
  let extras = null;
  let cursor = 0;

  function draw() {
    const height = extras ? 164 : 96;
    box.setAttribute("viewBox", `0 0 ${W} ${height}`); box.setAttribute("height", height);
    box.replaceChildren();
    const risky = clip.risky === null ? "#b2bec3" : clip.risky ? "#d9483b" : "#2f9e5b";
    box.append(svg("rect", { x: 20, y: 4, width: W - 40, height: 14, fill: risky, opacity: 0.25 }));
    const mean = clip.risk_mean === null ? "unlabelled" : `label ${clip.risk_mean.toFixed(2)} from ${clip.risk_count} rating(s)`
      + (clip.risky ? " · risky" : " · safe");
    box.append(svg("text", { x: 24, y: 15, "font-size": 11, fill: "#1d2430", class: "label-text" },
      `${mean}${clip.ignored ? " · IGNORED" : ""}`));
    box.append(svg("line", { x1: 20, x2: W - 20, y1: 40, y2: 40, stroke: "#6b7380" }));
    const step = Math.max(1, Math.ceil(n / 20));
    frames.forEach((f, i) => {
      if (i % step) return;
      box.append(svg("line", { x1: x(i), x2: x(i), y1: 36, y2: 44, stroke: "#6b7380" }));
      box.append(svg("text", { x: x(i), y: 56, "font-size": 10, "text-anchor": "middle", fill: "#6b7380" }, f));
    });
    if (clip.trim) {
      const a = frames.findIndex((f) => f >= clip.trim.first_frame), b = frames.findLastIndex((f) => f <= clip.trim.last_frame);
      if (a > 0) box.append(svg("rect", { x: 0, y: 20, width: x(a) - 0, height: height - 20, fill: "#000", opacity: 0.18, class: "trim-out" }));
      if (b >= 0 && b < n - 1) box.append(svg("rect", { x: x(b), y: 20, width: W - x(b), height: height - 20, fill: "#000", opacity: 0.18, class: "trim-out" }));
      box.append(svg("text", { x: x(Math.max(a, 0)) + 3, y: 32, "font-size": 10, fill: "#333" }, `trim ${clip.trim.first_frame}–${clip.trim.last_frame}`));
    }
    for (const ev of clip.events || []) {
      const p = posOf(ev.frame);
      if (p === null) continue;
      const tri = svg("path", { d: `M${x(p)},62 l-6,10 h12 z`, fill: "#c98a00", class: "event" });
      tri.append(svg("title", {}, `frame ${ev.frame}: ${ev.label}`));
      box.append(tri);
    }
    const firstEvent = (clip.events || []).find((e) => posOf(e.frame) !== null);
    if (firstEvent) box.append(svg("text", { x: x(posOf(firstEvent.frame)) + 8, y: 72, "font-size": 10, fill: "#8a5d00" }, firstEvent.label));
    if (clip.collision_frame !== null && posOf(clip.collision_frame) !== null) {
      const p = posOf(clip.collision_frame);
      box.append(svg("line", { x1: x(p), x2: x(p), y1: 20, y2: height, stroke: "#d9483b", "stroke-width": 3, class: "collision" }));
      box.append(svg("text", { x: x(p) - 4, y: 88, "font-size": 11, fill: "#d9483b", "text-anchor": "end" }, `collision (frame ${clip.collision_frame})`));
    }
    if (extras) drawModel(height);
    box.append(svg("line", { x1: x(cursor), x2: x(cursor), y1: 20, y2: height, stroke: "#1f6feb", "stroke-width": 2, class: "cursor" }));
  }

  function drawModel(height) {
    const top = 96, band = 34;
    const yOf = (p) => top + band - p * band;
    box.append(svg("rect", { x: 20, y: top, width: W - 40, height: band, fill: "#f0f3f7" }));
    box.append(svg("line", { x1: 20, x2: W - 20, y1: yOf(extras.threshold), y2: yOf(extras.threshold), stroke: "#999", "stroke-dasharray": "4 3" }));
    const pts = extras.frames.map((f) => [posOf(f.frame), f.prob]).filter(([p, v]) => p !== null && v !== null);
    box.append(svg("polyline", { points: pts.map(([p, v]) => `${x(p)},${yOf(v)}`).join(" "), fill: "none", stroke: "#d9483b", "stroke-width": 2, class: "prob" }));
    box.append(svg("text", { x: 24, y: top + 10, "font-size": 10, fill: "#d9483b" }, `${extras.probName} (dashed: threshold ${extras.threshold})`));
    const att = extras.frames.map((f) => f.attention).filter((v) => v !== null);
    if (att.length) {
      const max = Math.max(...att), min = Math.min(...att);
      const wide = (W - 40) / Math.max(1, n - 1);
      extras.frames.forEach((f) => {
        const p = posOf(f.frame);
        if (p === null || f.attention === null) return;
        const x0 = Math.max(20, x(p) - wide / 2), x1 = Math.min(W - 20, x(p) + wide / 2);
        const level = max > min ? (f.attention - min) / (max - min) : 1;
        const r = svg("rect", { x: x0, y: top + band + 4, width: Math.max(1, x1 - x0 - 1), height: 10, fill: "#1f6feb",
          opacity: (0.12 + 0.88 * level).toFixed(3), class: "attention" });
        r.append(svg("title", {}, `frame ${f.frame}: attention ${f.attention.toFixed(4)}`));
        box.append(r);
      });
      box.append(svg("text", { x: W - 22, y: top + band + 26, "font-size": 10, fill: "#1f6feb", "text-anchor": "end" }, `temporal attention (shade: ${min.toFixed(3)} → ${max.toFixed(3)})`));
    }
  }

  box.addEventListener("click", (ev) => {
    const rect = box.getBoundingClientRect();
    const u = ((ev.clientX - rect.left) / rect.width) * W;
    onSeek(Math.max(0, Math.min(n - 1, Math.round(((u - 20) / (W - 40)) * (n - 1)))));
  });
  draw();
  return {
    el: root,
    setCursor(pos) { cursor = pos; const c = box.querySelector(".cursor"); if (c) { c.setAttribute("x1", x(pos)); c.setAttribute("x2", x(pos)); } },
    setClip(next) { Object.assign(clip, next); draw(); },
    setModel(model) { extras = model; draw(); },
  };
}
