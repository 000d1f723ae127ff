// Annotator: a labeller name entered once, rating 1-5, ignore, non-destructive trim, next
// unlabelled clip; every change is saved at once. Keys: 1-5 rate, i ignore, [ ] trim, c clear, n next.
import { get, h, labelText, post, status } from "./api.js";
import { createPlayer, loadClip } from "./player.js";

const NAME_KEY = "rs2v-labeller";

function nameForm(onSet) {
  const input = h("input", { type: "text", placeholder: "your name", maxlength: 64, "data-testid": "labeller-input" });
  const form = h("form", { class: "panel", "data-testid": "labeller-form", onsubmit: (ev) => {
    ev.preventDefault();
    const name = input.value.trim();
    if (!/^[\w][\w .@-]*$/u.test(name)) { status("name: letters, digits, space, . @ - only", true); return; }
    localStorage.setItem(NAME_KEY, name); onSet(name);
  } }, h("h3", {}, "Who is labelling?"), h("p", { class: "muted" }, "Entered once; your votes are kept under this name."),
  input, " ", h("button", { class: "primary", type: "submit" }, "Start"));
  setTimeout(() => input.focus(), 0);
  return form;
}

export async function annotatorPage(view, { info, clipId }) {
  let labeller = localStorage.getItem(NAME_KEY);
  if (!labeller) {
    await new Promise((resolve) => view.replaceChildren(nameForm((name) => { labeller = name; resolve(); })));
  }
  let clip = await loadClip(clipId);
  const left = h("div", { class: "grow" });
  const side = h("div", { class: "panel", style: "flex:0 0 320px", "data-testid": "annotator" });
  view.replaceChildren(h("h2", {}, `Annotate ${clip.clip_id}`), h("div", { class: "row" }, left, side));
  const player = await createPlayer(left, clip, { info });

  const meanEl = h("div", { class: "big", "data-testid": "label-mean" });
  const votesEl = h("div", { class: "muted", "data-testid": "votes" });
  const stars = h("div", { class: "stars" }, [1, 2, 3, 4, 5].map((r) => h("button", { "data-rating": r, onclick: () => rate(r) }, r)));
  const ignoreBtn = h("button", { "data-testid": "ignore", onclick: () => setIgnored(!clip.ignored) });
  const trimEl = h("div", { "data-testid": "trim" });
  const history = h("div", { class: "history" });

  function draw() {
    meanEl.textContent = clip.risk_mean === null ? "unlabelled" : `${clip.risk_mean.toFixed(2)} · ${clip.risky ? "risky" : "safe"}`;
    meanEl.dataset.mean = clip.risk_mean === null ? "" : clip.risk_mean.toFixed(4);
    votesEl.textContent = `${labelText(clip.risk_mean, clip.risk_count)} · votes: `
      + (Object.entries(clip.votes).map(([who, r]) => `${who} ${r}`).join(", ") || "none yet")
      + (clip.baseline_count ? ` · ${clip.baseline_count} earlier rating(s) from label.txt` : "");
    for (const b of stars.children) b.classList.toggle("sel", clip.votes[labeller] === +b.dataset.rating);
    ignoreBtn.textContent = clip.ignored ? "Ignored (i to undo)" : "Ignore clip (i)";
    ignoreBtn.classList.toggle("on", clip.ignored);
    trimEl.replaceChildren(h("span", {}, clip.trim ? `kept frames ${clip.trim.first_frame}–${clip.trim.last_frame}` : "not trimmed"), " ",
      h("button", { onclick: () => trim("start") }, "[ start here"), " ",
      h("button", { onclick: () => trim("end") }, "] end here"), " ",
      h("button", { onclick: () => trim("clear") }, "clear (c)"));
    history.replaceChildren(...clip.history.map((e) => h("div", {}, `${new Date(e.created_s * 1000).toLocaleTimeString()} `
      + `${e.labeller}: ${e.kind} ${JSON.stringify(e.value)}`)));
  }

  async function refresh(message) {
    const fresh = await loadClip(clip.clip_id);
    clip = Object.assign(clip, fresh);
    player.timeline.setClip(fresh);
    draw();
    status(message);
  }

  async function act(promise, message) {
    if (document.activeElement && document.activeElement.blur) document.activeElement.blur();
    try { await promise; await refresh(message); } catch (err) { status(err.message, true); }
  }
  const url = (what) => `/clips/${encodeURIComponent(clip.clip_id)}/${what}`;
  const rate = (rating) => act(post(url("rating"), { labeller, rating }), `saved: ${labeller} rated ${rating}`);
  const setIgnored = (ignored) => act(post(url("ignore"), { labeller, ignored }), ignored ? "saved: ignored" : "saved: not ignored");
  function trim(which) {
    const frames = clip.frame_list.map((f) => f.frame);
    let first = clip.trim ? clip.trim.first_frame : frames[0], last = clip.trim ? clip.trim.last_frame : frames[frames.length - 1];
    if (which === "clear") return act(post(url("trim"), { labeller, first_frame: null, last_frame: null }), "saved: trim cleared");
    if (which === "start") first = player.frame; else last = player.frame;
    if (first > last) { if (which === "start") last = frames[frames.length - 1]; else first = frames[0]; }
    return act(post(url("trim"), { labeller, first_frame: first, last_frame: last }), `saved: keep ${first}–${last}`);
  }
  async function next() {
    const answer = await get("/next", { labeller, after: clip.clip_id });
    if (answer.clip_id) location.hash = `#/annotate/${encodeURIComponent(answer.clip_id)}`;
    else status("no unlabelled clip left");
  }

  function onKey(ev) {
    if (ev.target.closest && ev.target.closest("input, textarea, select")) return;
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    const actions = { i: () => setIgnored(!clip.ignored), "[": () => trim("start"), "]": () => trim("end"),
      c: () => trim("clear"), n: next };
    if (/^[1-5]$/.test(ev.key)) { ev.preventDefault(); rate(+ev.key); } else if (actions[ev.key]) { ev.preventDefault(); actions[ev.key](); }
  }
  document.addEventListener("keydown", onKey);

  side.append(
    h("p", {}, "Labeller: ", h("b", { "data-testid": "labeller" }, labeller), " ",
      h("a", { href: "#", onclick: (ev) => { ev.preventDefault(); localStorage.removeItem(NAME_KEY); location.reload(); } }, "change")),
    h("h3", {}, "Label (mean of all votes)"), meanEl, votesEl,
    h("h3", { style: "margin-top:10px" }, "Your rating: 1 safe … 5 risky"), stars,
    h("div", { style: "margin-top:10px" }, ignoreBtn), h("h3", { style: "margin-top:10px" }, "Trim (nothing is deleted)"), trimEl,
    h("div", { style: "margin-top:10px" }, h("button", { class: "primary", onclick: next, "data-testid": "next" }, "Next unlabelled (n)")),
    h("p", { class: "muted" }, h("span", { class: "kbd" }, "1"), "–", h("span", { class: "kbd" }, "5"), " rate · ",
      h("span", { class: "kbd" }, "i"), " ignore · ", h("span", { class: "kbd" }, "["), h("span", { class: "kbd" }, "]"),
      " trim at the current frame · ", h("span", { class: "kbd" }, "c"), " clear · ", h("span", { class: "kbd" }, "n"), " next"),
    h("h3", {}, "History"), history);
  draw();
  return () => { player.destroy(); document.removeEventListener("keydown", onKey); };
}
