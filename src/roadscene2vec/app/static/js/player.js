// Clip player: dash-cam and bird's-eye frames in step, play at the clip's frame rate, scrub,
// step with the keyboard (←/→, space, Home/End), boxes overlaid, scene graph and timeline below.
import { fileUrl, get, h } from "./api.js";
import { createGraph } from "./graph.js";
import { createTimeline } from "./timeline.js";

const BOX_COLORS = { car: "#f2a541", truck: "#b5651d", bus: "#9b59b6", motorcycle: "#e67e22", bicycle: "#16a085",
  pedestrian: "#e84393", traffic_light: "#f1c40f", sign: "#dfe6e9" };

function preload(urls) {
  return urls.map((u) => { if (!u) return null; const img = new Image(); img.src = fileUrl(u); return img; });
}

/** Build a player for clip `clip` inside `container`; options: info, onFrame(pos, frame), scores(frame). */
export async function createPlayer(container, clip, { info, onFrame = null, scores = null } = {}) {
  const n = clip.frame_list.length;
  const fps = clip.fps || 10;
  const dash = h("img", { alt: "dash-cam", "data-testid": "dashcam" });
  const top = h("img", { alt: "bird's-eye", "data-testid": "topdown" });
  const overlay = h("canvas");
  const dashView = h("div", { class: "view grow" }, dash, overlay, h("span", { class: "caption" }, "dash-cam"));
  const topView = h("div", { class: "view", style: "flex:0 0 32%" }, top, h("span", { class: "caption" }, "bird's-eye"));
  const slider = h("input", { type: "range", min: 0, max: Math.max(0, n - 1), value: 0, "aria-label": "frame", "data-testid": "scrub" });
  const playBtn = h("button", { class: "primary", "data-testid": "play" }, "▶ Play");
  const label = h("span", { "data-testid": "frame-label", style: "min-width:170px" });
  const boxesToggle = h("input", { type: "checkbox", checked: clip.has_boxes, disabled: !clip.has_boxes });
  const graph = createGraph(info.relation_colors || {});
  const timeline = createTimeline(clip, (pos) => setFrame(pos));
  const dashImgs = preload(clip.frame_list.map((f) => f.dashcam));
  const topImgs = preload(clip.frame_list.map((f) => f.topdown));
  const boxes = clip.has_boxes ? await get(`/clips/${encodeURIComponent(clip.clip_id)}/boxes`) : {};
  const graphs = new Map();
  const graphFrames = new Set(clip.graph_frames || []);
  let pos = 0, timer = null, token = 0;

  function drawBoxes() {
    const frame = clip.frame_list[pos].frame;
    const w = dash.naturalWidth || 640, hgt = dash.naturalHeight || 360;
    overlay.width = w; overlay.height = hgt;
    const ctx = overlay.getContext("2d");
    ctx.clearRect(0, 0, w, hgt);
    if (!boxesToggle.checked) return;
    ctx.lineWidth = Math.max(1.5, w / 400); ctx.font = `${Math.max(10, w / 55)}px sans-serif`;
    for (const b of boxes[String(frame)] || []) {
      const [x0, y0, x1, y1] = b.xyxy_px;
      ctx.strokeStyle = BOX_COLORS[b.kind] || "#fff";
      ctx.setLineDash(b.occlusion > 0.5 ? [4, 3] : []);
      ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
      ctx.fillStyle = ctx.strokeStyle;
      if (y1 - y0 > 8) ctx.fillText(b.actor_id || b.kind, x0 + 2, Math.max(10, y0 - 2));
    }
  }

  async function drawGraph() {
    const frame = clip.frame_list[pos].frame;
    if (!info.store) { graph.message("No scene graphs: start rs2v app with --store STORE."); return; }
    if (!graphFrames.has(frame)) { graph.message(`Frame ${frame} is not in the store (not extracted, or trimmed away).`); return; }
    const mine = ++token;
    if (!graphs.has(frame)) graphs.set(frame, get(`/clips/${encodeURIComponent(clip.clip_id)}/graph`, { frame }));
    try {
      const g = await graphs.get(frame);
      if (mine === token) graph.show(g, scores ? scores(frame) : null);
    } catch (err) { graph.message(err.message); }
  }

  function setFrame(next) {
    pos = Math.max(0, Math.min(n - 1, next));
    const f = clip.frame_list[pos];
    if (dashImgs[pos]) dash.src = dashImgs[pos].src; else dash.removeAttribute("src");
    if (topImgs[pos]) top.src = topImgs[pos].src; else top.removeAttribute("src");
    slider.value = pos;
    label.textContent = `frame ${f.frame} (${pos + 1}/${n}) · ${(pos / fps).toFixed(2)} s`;
    label.dataset.frame = f.frame;
    timeline.setCursor(pos);
    drawBoxes();
    drawGraph();
    if (onFrame) onFrame(pos, f.frame);
  }

  function play() {
    if (timer) return;
    if (pos >= n - 1) setFrame(0);
    playBtn.textContent = "❚❚ Pause";
    let last = performance.now();
    const tick = (now) => {
      if (!timer) return;
      if (now - last >= 1000 / fps) { last += 1000 / fps; if (pos >= n - 1) { pause(); return; } setFrame(pos + 1); }
      timer = requestAnimationFrame(tick);
    };
    timer = requestAnimationFrame(tick);
  }
  function pause() { if (timer) cancelAnimationFrame(timer); timer = null; playBtn.textContent = "▶ Play"; }

  function onKey(ev) {
    // Keys typed into a field, or handled by the focused control itself (slider, buttons), are not ours.
    if (ev.target.closest && ev.target.closest("input, textarea, select, button")) return;
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    const keys = { ArrowRight: () => setFrame(pos + 1), ArrowLeft: () => setFrame(pos - 1), Home: () => setFrame(0),
      End: () => setFrame(n - 1), " ": () => (timer ? pause() : play()) };
    if (keys[ev.key]) { ev.preventDefault(); if (ev.key !== " ") pause(); keys[ev.key](); }
  }

  playBtn.addEventListener("click", () => { playBtn.blur(); if (timer) pause(); else play(); });
  slider.addEventListener("input", () => { pause(); setFrame(+slider.value); });
  slider.addEventListener("change", () => slider.blur());
  boxesToggle.addEventListener("change", drawBoxes);
  dash.addEventListener("load", drawBoxes);
  document.addEventListener("keydown", onKey);
  const legend = h("span", { class: "muted" }, `${fps} fps · `, h("span", { class: "kbd" }, "←"), " ", h("span", { class: "kbd" }, "→"),
    " step · ", h("span", { class: "kbd" }, "space"), " play");
  container.append(
    h("div", { class: "views" }, dashView, topView),
    h("div", { class: "controls" }, playBtn, slider, label, h("label", {}, boxesToggle, " boxes"), legend),
    timeline.el,
    h("div", { class: "panel", style: "margin-top:10px" }, h("h3", {}, "Scene graph"), graph.el));
  setFrame(0);
  return {
    get position() { return pos; }, get frame() { return clip.frame_list[pos].frame; }, setFrame, play, pause,
    timeline, redrawGraph: drawGraph, playing: () => timer !== null,
    destroy() { pause(); document.removeEventListener("keydown", onKey); },
  };
}

/** Fetch a clip's details. */
export function loadClip(clipId) { return get(`/clips/${encodeURIComponent(clipId)}`); }
