// Clips table: thumbnails, labels, flags; filter by text, scenario and flags; sort by any column.
import { fileUrl, get, h, labelText } from "./api.js";

const COLUMNS = [
  ["thumbnail", ""], ["clip_id", "Clip"], ["scenario", "Scenario"], ["frames", "Frames"],
  ["risk_mean", "Label mean (count)"], ["labellers", "Labellers"], ["risky", "Risky"],
  ["collision", "Collision"], ["injection", "Injected"], ["ignored", "Ignored"], ["trim", "Trimmed"],
];

function flag(value, yes = "yes", cls = "") {
  if (value === null || value === undefined) return h("span", { class: "muted" }, "?");
  return value ? h("span", { class: `tag ${cls}` }, yes) : h("span", { class: "muted" }, "no");
}

function sortKey(row, key) {
  const v = row[key];
  if (key === "clip_id") return parseInt(v, 10) + v.length / 1e6;
  if (key === "labellers") return v.length;
  if (key === "trim") return v ? 1 : 0;
  if (v === null || v === undefined) return -Infinity;
  return typeof v === "boolean" ? Number(v) : v;
}

export async function clipsPage(view) {
  const rows = await get("/clips");
  const state = { sort: "clip_id", dir: 1, text: "", scenario: "", flag: "" };
  const scenarios = [...new Set(rows.map((r) => r.scenario))].sort();
  const body = h("tbody");
  const count = h("span", { class: "muted" });
  const head = h("tr", {}, COLUMNS.map(([key, label]) => h("th", {
    "data-key": key, onclick: () => { state.dir = state.sort === key ? -state.dir : 1; state.sort = key; draw(); },
  }, label)));
  const tests = {
    "": () => true, risky: (r) => r.risky === true, safe: (r) => r.risky === false, unlabelled: (r) => r.risk_mean === null,
    collision: (r) => r.collision === true, ignored: (r) => r.ignored, trimmed: (r) => !!r.trim,
    "not-ignored": (r) => !r.ignored,
  };

  function draw() {
    const text = state.text.toLowerCase();
    const shown = rows.filter((r) => (!text || r.clip_id.toLowerCase().includes(text) || (r.injection || "").includes(text))
      && (!state.scenario || r.scenario === state.scenario) && tests[state.flag](r));
    shown.sort((a, b) => { const x = sortKey(a, state.sort), y = sortKey(b, state.sort); return (x < y ? -1 : x > y ? 1 : 0) * state.dir; });
    body.replaceChildren(...shown.map((r) => h("tr", { "data-clip": r.clip_id },
      h("td", {}, r.thumbnail ? h("img", { src: fileUrl(r.thumbnail), alt: "", loading: "lazy" }) : ""),
      h("td", {}, h("a", { href: `#/clip/${encodeURIComponent(r.clip_id)}` }, r.clip_id),
        r.errors.length ? h("span", { class: "tag warn", title: r.errors.join("\n") }, "!") : null),
      h("td", {}, r.scenario), h("td", {}, r.frames),
      h("td", {}, labelText(r.risk_mean, r.risk_count)), h("td", {}, r.labellers.join(", ") || "–"),
      h("td", {}, r.risky === null ? h("span", { class: "muted" }, "unlabelled") : flag(r.risky, "risky", "risky")),
      h("td", {}, flag(r.collision, r.collision_frame !== null ? `frame ${r.collision_frame}` : "yes", "risky")),
      h("td", {}, r.injection || h("span", { class: "muted" }, "–")),
      h("td", {}, flag(r.ignored, "ignored", "warn")),
      h("td", {}, r.trim ? h("span", { class: "tag" }, `${r.trim.first_frame}–${r.trim.last_frame}`) : h("span", { class: "muted" }, "no")),
    )));
    for (const th of head.children) th.textContent = COLUMNS.find(([k]) => k === th.dataset.key)[1]
      + (th.dataset.key === state.sort ? (state.dir > 0 ? " ▲" : " ▼") : "");
    count.textContent = `${shown.length} of ${rows.length} clips`;
  }

  const filters = h("div", { class: "filters" },
    h("input", { type: "search", placeholder: "filter by id or injection", id: "clip-filter",
      oninput: (e) => { state.text = e.target.value; draw(); } }),
    h("select", { id: "scenario-filter", onchange: (e) => { state.scenario = e.target.value; draw(); } },
      h("option", { value: "" }, "all scenarios"), scenarios.map((s) => h("option", { value: s }, s))),
    h("select", { id: "flag-filter", onchange: (e) => { state.flag = e.target.value; draw(); } },
      Object.keys(tests).map((k) => h("option", { value: k }, k || "all clips"))),
    count);
  view.replaceChildren(h("h2", {}, "Clips"), filters, h("table", { class: "clips" }, h("thead", {}, head), body));
  draw();
}
