// Model view: the clip's risk probability, per-frame probabilities and temporal attention on the
// timeline, pooling scores as node colours (kept nodes ringed). Same numbers as `rs2v explain`.
import { get, h } from "./api.js";
import { createPlayer, loadClip } from "./player.js";

export async function modelPage(view, { info, clipId }) {
  if (!info.model) { view.replaceChildren(h("p", { class: "error" }, "No model: start rs2v app with --checkpoint CKPT.")); return null; }
  const clip = await loadClip(clipId);
  view.replaceChildren(h("h2", {}, `Model view ${clip.clip_id}`), h("p", { class: "muted" }, "Computing…"));
  const model = await get(`/clips/${encodeURIComponent(clipId)}/model`);
  const left = h("div", { class: "grow" });
  const frameInfo = h("dl", { class: "kv", "data-testid": "frame-model" });
  const side = h("div", { class: "panel", style: "flex:0 0 300px", "data-testid": "model-panel" },
    h("h3", {}, `${model.model} · ${model.task}`),
    h("div", { class: "big", "data-testid": "risk-prob" }, model.risk_prob === null ? "–" : model.risk_prob.toFixed(3)),
    h("p", { class: "muted" }, `${model.per_frame ? "max P(collision) over frames" : "P(risky)"} · predicted `
      + `${model.prediction ? "positive" : "negative"} at threshold ${model.threshold} · label `
      + `${model.label === 1 ? "risky" : model.label === 0 ? "safe" : "unknown"}`),
    h("h3", {}, "This frame"), frameInfo,
    h("p", { class: "muted" }, model.has_pooling ? "Node colours: SAGPool score (pale low → red high); grey: dropped; "
      + "bold ring: kept." : "This model has no pooling: no node scores."),
    h("p", { class: "muted" }, `checkpoint ${model.checkpoint}; the numbers are those rs2v explain writes.`));
  view.replaceChildren(h("h2", {}, `Model view ${clip.clip_id}`), h("div", { class: "row" }, left, side));
  const byFrame = new Map(model.frames.map((f) => [f.frame, f]));
  const scores = (frame) => (model.has_pooling ? model.node_scores[String(frame)] || {} : null);
  const onFrame = (pos, frame) => {
    const f = byFrame.get(frame);
    const kept = Object.entries(model.node_scores[String(frame)] || {}).filter(([, s]) => s.kept && s.score !== null)
      .sort((a, b) => b[1].score - a[1].score);
    frameInfo.replaceChildren(
      h("dt", {}, model.prob_name), h("dd", {}, f && f.prob !== null ? f.prob.toFixed(3) : "– (not in the store)"),
      h("dt", {}, "attention"), h("dd", {}, f && f.attention !== null ? f.attention.toFixed(4) : "–"),
      h("dt", {}, "kept nodes"), h("dd", { "data-testid": "kept-nodes" }, kept.map(([id, s]) => `${id} ${s.score.toFixed(2)}`).join(", ") || "–"));
  };
  const player = await createPlayer(left, clip, { info, scores, onFrame });
  player.timeline.setModel({ frames: model.frames, threshold: model.threshold, probName: model.prob_name });
  onFrame(player.position, player.frame);
  return () => player.destroy();
}
