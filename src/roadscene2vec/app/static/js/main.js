// Hash router: #/clips, #/clip/ID, #/annotate/ID, #/model/ID, #/calibrate/ID.
import { get, h, status } from "./api.js";
import { clipsPage } from "./clips.js";
import { playerPage } from "./player_page.js";
import { annotatorPage } from "./annotator.js";
import { modelPage } from "./model.js";
import { calibratePage } from "./calibrate.js";

const pages = { clips: clipsPage, clip: playerPage, annotate: annotatorPage, model: modelPage, calibrate: calibratePage };
let info = null;
let cleanup = null;

function nav(page, clipId) {
  const el = document.getElementById("nav");
  el.replaceChildren();
  const link = (name, label, href) => h("a", { href, class: page === name ? "active" : null }, label);
  el.append(link("clips", "Clips", "#/clips"));
  if (clipId) {
    const id = encodeURIComponent(clipId);
    el.append(link("clip", "Player", `#/clip/${id}`), link("annotate", "Annotate", `#/annotate/${id}`));
    if (info.model) el.append(link("model", "Model", `#/model/${id}`));
    el.append(link("calibrate", "Calibrate", `#/calibrate/${id}`));
  }
}

async function route() {
  if (cleanup) { cleanup(); cleanup = null; }
  const [, page = "clips", rawId] = location.hash.split("/");
  const clipId = rawId ? decodeURIComponent(rawId) : null;
  const render = pages[page] || clipsPage;
  nav(pages[page] ? page : "clips", clipId);
  const view = document.getElementById("view");
  view.replaceChildren(h("p", { class: "muted" }, "Loading…"));
  try {
    cleanup = (await render(view, { info, clipId })) || null;
  } catch (err) {
    view.replaceChildren(h("p", { class: "error" }, String(err.message || err)));
  }
}

async function start() {
  try { info = await get("/info"); } catch (err) { status(err.message, true); return; }
  document.title = `roadscene2vec · ${info.dataset}`;
  window.addEventListener("hashchange", route);
  route();
}
start();
