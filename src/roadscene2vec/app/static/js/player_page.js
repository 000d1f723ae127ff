// Player page: the clip player alone, with the clip's facts beside the title.
import { h, labelText } from "./api.js";
import { createPlayer, loadClip } from "./player.js";

export async function playerPage(view, { info, clipId }) {
  const clip = await loadClip(clipId);
  const facts = h("p", { class: "muted" }, `${clip.scenario} · ${clip.frames} frames at ${clip.fps} fps · label `
    + `${labelText(clip.risk_mean, clip.risk_count)}${clip.injection ? " · injected " + clip.injection : ""}`
    + `${clip.collision ? " · collision at frame " + clip.collision_frame : ""}`);
  const body = h("div");
  view.replaceChildren(h("h2", {}, `Clip ${clip.clip_id}`), facts, body);
  const player = await createPlayer(body, clip, { info });
  return () => player.destroy();
}
