// HTTP side: RPC proxy, login, and the notice line where every result or error is shown.

const noticeEl = () => document.getElementById("notice");
const logEl = () => document.getElementById("log");

export function notice(text, kind = "ok") {
  const el = noticeEl();
  el.textContent = text;
  el.className = kind;
  const line = document.createElement("div");
  line.className = kind;
  line.textContent = `${new Date().toLocaleTimeString()} ${text}`;
  const log = logEl();
  log.prepend(line);
  while (log.childElementCount > 50) log.lastElementChild.remove();
}

export class RpcError extends Error {}

// One RPC through the console: POST /api/rpc/<service>/<name>. Resolves to the reply map when
// it is ok; otherwise shows the error verbatim and throws RpcError. `quiet` skips the ok notice,
// `silent` the error notice too (the caller shows the outcome itself).
export async function rpc(service, name, body = null, { vehicle = null, quiet = false, label = null, timeoutS = null, silent = false } = {}) {
  const query = new URLSearchParams();
  if (vehicle) query.set("vehicle", vehicle);
  if (timeoutS) query.set("timeout_s", String(timeoutS));
  const url = `/api/rpc/${encodeURIComponent(service)}/${encodeURIComponent(name)}?${query}`;
  const what = label || `${service} ${name}`;
  let reply;
  try {
    const resp = await fetch(url, {
      method: "POST", credentials: "same-origin",
      headers: { "Content-Type": "application/json" },
      body: body === null ? "" : JSON.stringify(body),
    });
    reply = await resp.json().catch(() => ({ ok: false, error: `HTTP ${resp.status}` }));
    if (resp.status === 401) reply.error = reply.error || "operator login required";
  } catch (err) {
    reply = { ok: false, error: `console unreachable: ${err.message}` };
  }
  if (!reply.ok) {
    if (!silent) notice(`${what}: ${reply.error}`, "error");
    throw new RpcError(reply.error);
  }
  if (!quiet) notice(`${what}: ok`, "ok");
  return reply;
}

export async function postJson(url, body) {
  const resp = await fetch(url, {
    method: "POST", credentials: "same-origin",
    headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
  });
  return { status: resp.status, resp };
}

export async function login(password) {
  const { status, resp } = await postJson("/api/login", { password });
  const reply = await resp.json().catch(() => ({ ok: false, error: `HTTP ${status}` }));
  if (!reply.ok) notice(`login: ${reply.error}`, "error");
  else notice("logged in as operator", "ok");
  return !!reply.ok;
}

export async function logout() {
  await postJson("/api/logout", {});
  notice("logged out", "ok");
}

// Parse the comma/space separated numbers of a form field. Returns undefined for an empty
// field and throws Error naming the field for anything that is not a finite number.
export function numbers(input, label) {
  const text = input.value.trim();
  input.classList.remove("invalid");
  if (text === "") return undefined;
  const parts = text.split(/[\s,;]+/).filter(Boolean);
  const values = parts.map(Number);
  if (values.some((v) => !Number.isFinite(v))) {
    input.classList.add("invalid");
    throw new Error(`${label}: "${text}" is not a number`);
  }
  return values;
}

export function number(input, label) {
  const v = numbers(input, label);
  if (v === undefined) return undefined;
  if (v.length !== 1) {
    input.classList.add("invalid");
    throw new Error(`${label}: give one number`);
  }
  return v[0];
}
