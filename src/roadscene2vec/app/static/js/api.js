// Requests to the app's JSON API, with the start-up token when the server asks for one.
const params = new URLSearchParams(location.search);
if (params.get("token")) sessionStorage.setItem("rs2v-token", params.get("token"));
const token = sessionStorage.getItem("rs2v-token");

function headers(extra = {}) {
  return token ? { ...extra, "X-RS2V-Token": token } : extra;
}

async function parse(response) {
  const text = await response.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch { body = { error: text }; }
  if (!response.ok) throw new Error((body && body.error) || `${response.status} ${response.statusText}`);
  return body;
}

/** GET a JSON resource under /api. */
export async function get(path, query = {}) {
  const qs = new URLSearchParams(query).toString();
  return parse(await fetch(`/api${path}${qs ? "?" + qs : ""}`, { headers: headers() }));
}

/** POST a JSON body to /api; returns the decoded answer. */
export async function post(path, body) {
  return parse(await fetch(`/api${path}`, {
    method: "POST", headers: headers({ "Content-Type": "application/json" }), body: JSON.stringify(body),
  }));
}

/** POST a JSON body and return the answer as an object URL (images). */
export async function postBlob(path, body) {
  const response = await fetch(`/api${path}`, {
    method: "POST", headers: headers({ "Content-Type": "application/json" }), body: JSON.stringify(body),
  });
  if (!response.ok) await parse(response);
  return URL.createObjectURL(await response.blob());
}

/** URL of a dataset file (images) given its path relative to the dataset root. */
export function fileUrl(relative) {
  return "/files/dataset/" + relative.split("/").map(encodeURIComponent).join("/");
}

/** Show a short message in the header (errors in red). */
export function status(message, isError = false) {
  const el = document.getElementById("status");
  el.textContent = message;
  el.className = "status" + (isError ? " error" : "");
  el.style.color = isError ? "#ffb4ab" : "";
}

/** Create an element: h("div", {class: "x"}, child, "text"). */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on")) el.addEventListener(k.slice(2), v);
    else if (k === "class") el.className = v;
    else el.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined) el.append(c instanceof Node ? c : String(c));
  return el;
}

/** The label mean as text ("3.50 (2)") or a dash. */
export function labelText(mean, count) {
  return mean === null || mean === undefined ? "–" : `${mean.toFixed(2)} (${count})`;
}
