// Bird's-eye calibration: click two points on the left lane line, two on the right one, then the
// top and bottom of one dash; the warped preview updates live (drag a point to adjust); save
// writes bev.json in the dataset root, the same file as `rs2v calibrate-bev`.
import { fileUrl, h, post, postBlob, status } from "./api.js";
import { loadClip } from "./player.js";

const NAMES = ["left line, point 1", "left line, point 2", "right line, point 1", "right line, point 2", "dash top", "dash bottom"];
const COLORS = ["#e63c3c", "#e63c3c", "#3cc83c", "#3cc83c", "#288cE6", "#288cE6"];

export async function calibratePage(view, { clipId }) {
  const clip = await loadClip(clipId);
  const withImages = clip.frame_list.filter((f) => f.dashcam);
  if (!withImages.length) { view.replaceChildren(h("p", { class: "error" }, "This clip has no dash-cam images.")); return null; }
  let frame = withImages[0];
  let points = [];
  let dragging = -1;
  const image = new Image();
  const canvas = h("canvas", { "data-testid": "calib-canvas" });
  const preview = h("img", { alt: "warped preview", "data-testid": "calib-preview" });
  const hint = h("p", { "data-testid": "calib-hint" });
  const result = h("dl", { class: "kv", "data-testid": "calib-result" });
  const saveBtn = h("button", { class: "primary", disabled: true, "data-testid": "calib-save" }, "Save bev.json");
  const picker = h("input", { type: "range", min: 0, max: withImages.length - 1, value: 0, "aria-label": "frame" });
  const frameLabel = h("span");
  let pending = 0;

  function segments() {
    const p = points.map(([x, y]) => [Math.round(x * 10) / 10, Math.round(y * 10) / 10]);
    return { left: [...p[0], ...p[1]], right: [...p[2], ...p[3]], dash: [...p[4], ...p[5]] };
  }
  function draw() {
    const ctx = canvas.getContext("2d");
    ctx.drawImage(image, 0, 0);
    const r = Math.max(3, image.naturalWidth / 160);
    ctx.lineWidth = Math.max(1.5, image.naturalWidth / 320);
    for (let i = 0; i < points.length; i++) {
      ctx.fillStyle = ctx.strokeStyle = COLORS[i];
      ctx.beginPath(); ctx.arc(points[i][0], points[i][1], r, 0, 2 * Math.PI); ctx.fill();
      if (i % 2 === 1) { ctx.beginPath(); ctx.moveTo(...points[i - 1]); ctx.lineTo(...points[i]); ctx.stroke(); }
    }
    hint.textContent = points.length < 6 ? `Click: ${NAMES[points.length]} (${points.length}/6)` : "All six points set: drag one to adjust.";
  }
  async function update() {
    saveBtn.disabled = points.length < 6;
    if (points.length < 6) { result.replaceChildren(); preview.removeAttribute("src"); return; }
    const body = { clip_id: clip.clip_id, frame: frame.frame, ...segments() };
    const mine = ++pending;
    try {
      const answer = await post("/calibration", body);
      const url = await postBlob("/calibration/preview", body);
      if (mine !== pending) return;
      preview.src = url;
      result.replaceChildren(...Object.entries({ ...answer.bev, "horizon row (px)": answer.horizon_row_px,
        "warped lines' angle (deg)": answer.parallel_error_deg }).flatMap(([k, v]) => [h("dt", {}, k), h("dd", {}, String(v))]));
      status("preview updated");
    } catch (err) { if (mine === pending) { result.replaceChildren(h("dd", { class: "error" }, err.message)); status(err.message, true); } }
  }
  function at(ev) {
    const rect = canvas.getBoundingClientRect();
    return [((ev.clientX - rect.left) / rect.width) * canvas.width, ((ev.clientY - rect.top) / rect.height) * canvas.height];
  }
  canvas.addEventListener("mousedown", (ev) => {
    const p = at(ev), near = points.findIndex(([x, y]) => Math.hypot(x - p[0], y - p[1]) < image.naturalWidth / 60);
    if (near >= 0) { dragging = near; return; }
    if (points.length < 6) { points.push(p); draw(); update(); }
  });
  canvas.addEventListener("mousemove", (ev) => { if (dragging >= 0) { points[dragging] = at(ev); draw(); } });
  const up = () => { if (dragging >= 0) { dragging = -1; update(); } };
  window.addEventListener("mouseup", up);
  saveBtn.addEventListener("click", async () => {
    try {
      const answer = await post("/calibration", { clip_id: clip.clip_id, frame: frame.frame, ...segments(), save: true });
      status(`saved ${answer.saved} in the dataset root`);
    } catch (err) { status(err.message, true); }
  });
  function load() {
    frameLabel.textContent = `frame ${frame.frame}`;
    image.onload = () => { canvas.width = image.naturalWidth; canvas.height = image.naturalHeight; draw(); update(); };
    image.src = fileUrl(frame.dashcam);
  }
  picker.addEventListener("input", () => { frame = withImages[+picker.value]; load(); });
  const reset = h("button", { onclick: () => { points = []; draw(); update(); } }, "Reset points");
  view.replaceChildren(h("h2", {}, `Bird's-eye calibration · ${clip.clip_id}`),
    h("p", { class: "muted" }, "Pick a frame of a straight, flat road. Lane width 12 ft and dash length 10 ft, as rs2v calibrate-bev."),
    h("div", { class: "controls" }, picker, frameLabel, reset, saveBtn),
    h("div", { class: "row calib" },
      h("div", { class: "grow panel" }, hint, canvas),
      h("div", { class: "grow panel" }, h("h3", {}, "Original | warped preview"), preview, h("h3", { style: "margin-top:8px" }, "Parameters"), result)));
  load();
  return () => window.removeEventListener("mouseup", up);
}
